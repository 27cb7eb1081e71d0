//! `coal bench quality`: its image comparison on tiny images, its plot without a font, and the
//! command end to end at a tiny size under the validation layer. No timing is asserted.

mod common;

use coal_bench::quality::metrics::{compare, psnr};
use coal_bench::quality::plot::{plot, Series};
use common::run::{assert_clean_run, assert_exit, coal};
use image::{GenericImageView, Rgba, RgbaImage};
use std::path::PathBuf;

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("coal-bench-quality-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// A 32x32 gradient with some structure, so FLIP's filters have edges to see.
fn gradient() -> RgbaImage {
    RgbaImage::from_fn(32, 32, |x, y| Rgba([(x * 8) as u8, (y * 8) as u8, ((x ^ y) * 8) as u8, 255]))
}

#[test]
fn identical_images_have_no_error() {
    let a = gradient();
    let e = compare(&a, &a.clone());
    assert_eq!(e.flip_mean, 0.0);
    assert!(e.psnr_db.is_infinite());
    assert_eq!(e.psnr_text(), "inf");
}

#[test]
fn a_changed_image_has_some_error() {
    let a = gradient();
    let mut b = a.clone();
    for y in 8..16 {
        for x in 8..16 {
            b.put_pixel(x, y, Rgba([255, 255, 255, 255]));
        }
    }
    let e = compare(&a, &b);
    assert!(e.flip_mean > 0.0 && e.flip_mean <= 1.0, "{}", e.flip_mean);
    assert!(e.psnr_db.is_finite() && e.psnr_db > 0.0, "{}", e.psnr_db);
    // The metric ignores alpha: the output is opaque.
    let mut c = a.clone();
    c.put_pixel(0, 0, Rgba([0, 0, 0, 0]));
    assert!(psnr(a.as_raw(), c.as_raw()).is_infinite());
}

#[test]
fn plot_is_drawn_without_a_font() {
    let dir = temp_dir("plot");
    let path = dir.join("p.png");
    let series =
        vec![Series { name: "knob".into(), points: vec![(1.0, 0.1, "a".into()), (2.0, 0.0, "b".into())] }];
    let text = plot(&path, (200, 100), "t", ("x", "y"), &series, None).expect("plot");
    assert!(!text);
    assert_eq!(image::open(&path).expect("a PNG").dimensions(), (200, 100));
}

#[test]
fn missing_scene_file_exits_2_naming_it() {
    let o = coal(&["bench", "quality", "--scene", "no/such.scene.ron", "--out-dir", "/tmp"]);
    assert_exit(&o, 2, false);
    let stderr = String::from_utf8_lossy(&o.stderr);
    let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error:")).collect();
    assert_eq!(errors.len(), 1, "{stderr}");
    assert!(errors[0].contains("no/such.scene.ron"), "{}", errors[0]);
}

#[test]
fn bench_quality_writes_a_table_row_per_setting_and_a_plot() {
    let dir = temp_dir("e2e");
    // 64x64: the bloom chain starts at 32x32, whose full mip chain has the six levels the bloom
    // knob's reference uses (a smaller image caps the levels, and 5 would equal 6).
    let o =
        coal(&["bench", "quality", "--size", "64x64", "--frames", "1", "--out-dir", dir.to_str().unwrap()]);
    assert_clean_run(&o);
    let table = std::fs::read_to_string(dir.join("quality.md")).expect("quality.md");
    let rows: Vec<&str> = table.lines().filter(|l| l.starts_with("| ") && !l.starts_with("| knob")).collect();
    let knobs = coal_bench::quality::knobs();
    assert_eq!(rows.len(), knobs.iter().map(|k| k.settings.len()).sum::<usize>(), "{table}");
    for knob in &knobs {
        for (setting, _) in &knob.settings {
            let prefix = format!("| {} | {setting} |", knob.name);
            assert!(rows.iter().any(|r| r.starts_with(&prefix)), "no row {prefix} in\n{table}");
        }
    }
    // Each knob's error must shrink as the setting nears its reference, an expectation that
    // does not come from the comparison itself: more bloom levels approach the 6-level bloom,
    // bigger shadow maps the 4096 one, and every setting that changes the image has some error.
    let flip = |knob: &str, setting: &str| -> f64 {
        let prefix = format!("| {knob} | {setting} |");
        let row = rows.iter().find(|r| r.starts_with(&prefix)).unwrap_or_else(|| panic!("{prefix}"));
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        cells[cells.len() - 3].parse().unwrap_or_else(|_| panic!("FLIP in {row}"))
    };
    let bloom: Vec<f64> = (0..=5).map(|n| flip("bloom levels", &n.to_string())).collect();
    assert!(
        bloom.windows(2).all(|w| w[0] >= w[1]) && bloom[0] > bloom[5] && bloom[5] > 0.0,
        "{bloom:?}\n{table}"
    );
    let sizes: Vec<f64> = ["512", "1024", "2048"].iter().map(|s| flip("shadow map size", s)).collect();
    assert!(sizes.windows(2).all(|w| w[0] >= w[1]) && sizes[0] > sizes[2], "{sizes:?}\n{table}");
    for (knob, setting) in
        [("render path", "deferred"), ("energy compensation", "off"), ("shadow filter", "pcf5x5")]
    {
        assert!(flip(knob, setting) > 0.0, "{knob} {setting} must differ from its reference\n{table}");
    }
    let plot = image::open(dir.join("quality.png")).expect("quality.png");
    assert!(plot.width() > 0 && plot.height() > 0);
}
