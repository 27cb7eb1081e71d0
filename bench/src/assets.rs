//! `coal bench assets`: OBJ and texture loading (decode; mips are made on the GPU at upload) on 1
//! and 2 threads.

use coal_engine::bench_stats::{alternate, ratio, Spread};
use coal_runtime::CliError;
use std::path::Path;
use std::time::{Duration, Instant};

/// One file the asset benchmark loads.
enum AssetJob {
    Obj(std::path::PathBuf),
    Texture(std::path::PathBuf),
}

/// Writes `count` procedural `size` x `size` PNGs (noise over gradients, so they do not
/// compress to nothing) into `dir`.
fn generate_textures(dir: &Path, count: usize, size: u32) -> Result<Vec<std::path::PathBuf>, CliError> {
    std::fs::create_dir_all(dir).map_err(|e| CliError::Input(format!("{}: {e}", dir.display())))?;
    let mut paths = Vec::with_capacity(count);
    for i in 0..count {
        let path = dir.join(format!("generated_{i}_{size}.png"));
        if !path.exists() {
            let mut state = 0x9e37_79b9_u32.wrapping_mul(i as u32 + 1);
            let image = image::RgbaImage::from_fn(size, size, |x, y| {
                // xorshift noise on top of a gradient: realistic PNG compression ratios.
                state ^= state << 13;
                state ^= state >> 17;
                state ^= state << 5;
                let n = (state & 31) as u8;
                image::Rgba([
                    (x * 255 / size) as u8 ^ n,
                    (y * 255 / size) as u8,
                    ((x + y + i as u32 * 40) & 255) as u8 ^ n,
                    255,
                ])
            });
            image.save(&path).map_err(|e| CliError::Input(format!("{}: {e}", path.display())))?;
        }
        paths.push(path);
    }
    Ok(paths)
}

/// `coal bench assets`: decode the demo's OBJ and texture plus `count` generated `size`-square
/// PNGs (decode only: the GPU makes the mips) on rayon pools of 1 and 2 threads; median of `rounds`.
pub fn assets(count: usize, size: u32, rounds: usize) -> Result<String, CliError> {
    use coal_engine::texture::{load_texture, ColorSpace};
    use rayon::prelude::*;
    let spot = coal_runtime::scenes::assets_dir().join("spot");
    let generated = generate_textures(&std::env::temp_dir().join("coal-bench-assets"), count, size)?;
    let mut jobs = vec![
        AssetJob::Obj(spot.join("spot_triangulated.obj")),
        AssetJob::Texture(spot.join("spot_texture.png")),
    ];
    jobs.extend(generated.into_iter().map(AssetJob::Texture));
    let file_size = |j: &AssetJob| match j {
        AssetJob::Obj(p) | AssetJob::Texture(p) => std::fs::metadata(p).map_or(0, |m| m.len()),
    };
    // Largest first, one file per task: the greedy schedule that keeps both threads busy.
    jobs.sort_by_key(|j| std::cmp::Reverse(file_size(j)));
    let bytes: u64 = jobs.iter().map(file_size).sum();
    let load_all = || -> Result<(), CliError> {
        jobs.par_iter().with_max_len(1).try_for_each(|job| match job {
            AssetJob::Obj(p) => coal_engine::load_obj(p).map(|_| ()),
            AssetJob::Texture(p) => load_texture(p, ColorSpace::Srgb).map(|_| ()),
        })?;
        Ok(())
    };
    let mut out = format!(
        "asset loading: Spot OBJ + texture and {count} generated {size}x{size} PNGs ({:.1} MB on disk), \
         decode (mips are blitted on the GPU), {} rounds alternating 1 and 2 threads; median (min-max)\n",
        bytes as f64 / 1e6,
        rounds.max(1)
    );
    let pool = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| CliError::Input(format!("cannot start {threads} threads: {e}")))
    };
    let (one, two) = (pool(1)?, pool(2)?);
    let timed = |pool: &rayon::ThreadPool| -> Result<Duration, CliError> {
        let t = Instant::now();
        pool.install(load_all)?;
        Ok(t.elapsed())
    };
    let samples = alternate(rounds, &mut [&mut || timed(&one), &mut || timed(&two)])?;
    let spreads: Vec<Spread> = samples.iter().map(|s| Spread::of_ms(s)).collect();
    out += &format!("{:>8} {:>24} {:>10}  {}\n", "threads", "ms", "MB/s", "1 thread over this");
    for (threads, spread) in [1, 2].into_iter().zip(&spreads) {
        out += &format!(
            "{threads:>8} {:>24} {:>10.1}  {}\n",
            spread.to_string(),
            bytes as f64 / 1e3 / spread.median,
            if threads == 1 { "-".to_owned() } else { ratio(spread, &spreads[0]) }
        );
    }
    Ok(out)
}
