//! `coal bench hierarchy`: a deep parent chain against the same number of siblings, each
//! loaded from a scene file and rendered headless, the two shapes alternating round by round.
//! The entities sit at the same world positions in both, so whatever differs is the cost of
//! depth. The goal is a chain within 2x of the siblings; this prints what it measured.

use coal_engine::bench_stats::Spread;
use coal_runtime::headless::{render_scene, RenderOptions};
use coal_runtime::scenes::scene_file;
use coal_runtime::CliError;
use coal_vk::context::Validation;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The two shapes of hierarchy compared.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    /// Every entity the child of the one before: depth = entity count.
    Chain,
    /// Every entity a root: depth 1.
    Siblings,
}

impl Shape {
    fn label(self) -> &'static str {
        match self {
            Shape::Chain => "chain",
            Shape::Siblings => "siblings",
        }
    }
}

/// A scene file of `entities` unit cubes in a row along +X, one unit apart: as a chain each is
/// one unit from its parent, as siblings each is placed at its world position directly.
pub fn hierarchy_scene_text(shape: Shape, entities: usize) -> String {
    let mut text = String::with_capacity(entities * 96 + 64);
    text.push_str("(version: 1, entities: [\n");
    for i in 0..entities {
        let (parent, x) = match shape {
            Shape::Chain if i > 0 => (format!("parent: Some({}), ", i - 1), 1.0),
            Shape::Chain => (String::new(), 0.0),
            Shape::Siblings => (String::new(), i as f32),
        };
        let _ = writeln!(
            text,
            "(id: {i}, {parent}transform: (translation: ({x:?}, 0.0, 0.0)), render: Some((model: Cube))),"
        );
    }
    text.push_str("])\n");
    text
}

/// One round of one shape.
#[derive(Clone, Copy, Debug)]
struct Round {
    /// Reading and parsing the file, checking the hierarchy, spawning, the first propagation.
    load: Duration,
    /// Device and renderer start-up, one frame's update, extraction, plan, record and readback.
    render: Duration,
}

/// `coal bench hierarchy`: `rounds` rounds of loading and rendering (at `size`; validation as `COAL_VALIDATION` and the build say)
/// an `entities`-deep chain and `entities` siblings, alternating; min, median and max of each,
/// and the chain's median over the siblings'.
pub fn hierarchy(entities: usize, rounds: usize, size: (u32, u32)) -> Result<String, CliError> {
    let rounds = rounds.max(1);
    let dir = std::env::temp_dir().join(format!("coal-bench-hierarchy-{}", std::process::id()));
    std::fs::create_dir_all(&dir)
        .map_err(|e| CliError::Input(format!("{}: cannot create: {e}", dir.display())))?;
    let write = |shape: Shape| -> Result<PathBuf, CliError> {
        let path = dir.join(format!("{}.scene.ron", shape.label()));
        std::fs::write(&path, hierarchy_scene_text(shape, entities))
            .map_err(|e| CliError::Input(format!("{}: cannot write: {e}", path.display())))?;
        Ok(path)
    };
    let shapes = [(Shape::Chain, write(Shape::Chain)?), (Shape::Siblings, write(Shape::Siblings)?)];
    let options = RenderOptions { size, validation: Validation::from_env(), ..RenderOptions::default() };
    let mut times: [Vec<Round>; 2] = [Vec::new(), Vec::new()];
    // One untimed round of each first: the pipeline cache and the page cache warm up there.
    for round in 0..=rounds {
        for (k, (_, path)) in shapes.iter().enumerate() {
            let measured = one_round(path, &options)?;
            if round > 0 {
                times[k].push(measured);
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(report(entities, size, &times))
}

fn one_round(path: &Path, options: &RenderOptions) -> Result<Round, CliError> {
    let start = Instant::now();
    let mut scene = scene_file(path, &|_| {})?;
    let loaded = Instant::now();
    let output = render_scene(&mut scene, options)?;
    if output.validated {
        coal_runtime::check_validation(&output.messages)?;
    }
    Ok(Round { load: loaded - start, render: loaded.elapsed() })
}

fn report(entities: usize, size: (u32, u32), times: &[Vec<Round>; 2]) -> String {
    let mut out = String::new();
    let rounds = times[0].len();
    let _ = writeln!(
        out,
        "hierarchy depth: {entities} entities as one chain and as siblings, loaded and rendered at {}x{}, \
         {rounds} alternating rounds (ms: min / median / max)",
        size.0, size.1
    );
    let _ = writeln!(out, "{:<10} {:>26} {:>26} {:>26}", "shape", "load", "render", "total");
    let mut spreads = [[Spread::default(); 3]; 2];
    for (k, shape) in [Shape::Chain, Shape::Siblings].into_iter().enumerate() {
        let t = &times[k];
        let columns = [
            Spread::of_ms(&t.iter().map(|r| r.load).collect::<Vec<_>>()),
            Spread::of_ms(&t.iter().map(|r| r.render).collect::<Vec<_>>()),
            Spread::of_ms(&t.iter().map(|r| r.load + r.render).collect::<Vec<_>>()),
        ];
        let _ = write!(out, "{:<10}", shape.label());
        for (c, s) in columns.into_iter().enumerate() {
            spreads[k][c] = s;
            let _ = write!(out, " {:>26}", format!("{:.0} / {:.0} / {:.0}", s.min, s.median, s.max));
        }
        out.push('\n');
    }
    let ratio = |c: usize| spreads[0][c].median / spreads[1][c].median.max(1e-9);
    let _ = writeln!(
        out,
        "{:<10} {:>26} {:>26} {:>26}",
        "chain/sib",
        format!("{:.2}x", ratio(0)),
        format!("{:.2}x", ratio(1)),
        format!("{:.2}x", ratio(2))
    );
    let _ = writeln!(
        out,
        "chain against siblings (total): {}",
        coal_engine::bench_stats::ratio(&spreads[1][2], &spreads[0][2])
    );
    let verdict = if ratio(2) <= 2.0 { "within" } else { "NOT within" };
    let _ = writeln!(out, "goal: the chain within 2x of the siblings (total): {verdict}");
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use coal_engine::scene_file::load_scene_str;

    #[test]
    fn the_chain_and_the_siblings_put_every_cube_at_the_same_world_position() {
        let load = |shape| {
            let text = hierarchy_scene_text(shape, 50);
            let (mut scene, _) =
                load_scene_str(&text, Path::new("h.scene.ron"), Path::new("."), &|_| {}).expect("it loads");
            let report = scene.update(0.0).propagation;
            let frame = scene.extract(1.0);
            let mut xs: Vec<f32> = frame.draws.iter().map(|d| d.world.w_axis.x).collect();
            xs.sort_by(f32::total_cmp);
            (report.levels, xs)
        };
        let (chain_levels, chain) = load(Shape::Chain);
        let (sibling_levels, siblings) = load(Shape::Siblings);
        assert_eq!((chain_levels, sibling_levels), (50, 1));
        assert_eq!(chain, siblings);
        assert_eq!(chain, (0..50).map(|i| i as f32).collect::<Vec<_>>());
    }
}
