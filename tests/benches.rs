//! Every `coal bench` subcommand at a tiny size under validation, so none of them rots: each
//! must finish, print every row it promises and write valid output files. No time is asserted.

mod common;

use common::run::{assert_exit, coal, coal_command, output_text};
use std::process::Output;

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The first line of stdout that starts (after indentation) with `label`.
fn row<'a>(text: &'a str, label: &str) -> &'a str {
    text.lines()
        .find(|l| l.trim_start().starts_with(label))
        .unwrap_or_else(|| panic!("no '{label}' row in:\n{text}"))
}

#[test]
fn bench_pipelines_prints_cold_and_warm_for_each_phase() {
    let o = coal(&["bench", "pipelines", "--rounds", "1"]);
    assert_exit(&o, 0, true);
    let text = stdout(&o);
    for phase in ["shaders", "pipelines", "first frame", "total"] {
        // "median (min-max)" for cold and for warm, then the comparison with its spread.
        let line = row(&text, phase);
        let spreads =
            line.match_indices('(').filter(|(i, _)| line[i + 1..].starts_with(|c: char| c.is_ascii_digit()));
        assert!(spreads.count() >= 2, "{line}");
        assert!(line.contains("x (") || line.contains("within noise"), "{line}");
    }
    assert!(text.contains("MESA_SHADER_CACHE_DISABLE=true"), "{text}");
}

#[test]
fn bench_assets_prints_one_and_two_threads() {
    let o = coal(&["bench", "assets", "--count", "1", "--size", "64", "--rounds", "2"]);
    assert_exit(&o, 0, false);
    let text = stdout(&o);
    let rows: Vec<&str> = text.lines().filter(|l| l.trim_start().starts_with(['1', '2'])).collect();
    assert_eq!(rows.len(), 2, "{text}");
    assert!(
        rows[1].contains("x (") || rows[1].contains("within noise"),
        "a ratio with its spread: {}",
        rows[1]
    );
}

#[test]
fn bench_frame_prints_every_row_at_a_tiny_size() {
    let o = coal(&["bench", "frame", "--frames", "1", "--size", "32x32", "--lights", "1", "--lights", "4"]);
    assert_exit(&o, 0, true);
    let text = stdout(&o);
    for label in ["forward", "deferred"] {
        assert!(
            text.lines().filter(|l| l.contains(label)).count() >= 2,
            "{label} at 1 and 4 lights:\n{text}"
        );
    }
    assert!(text.contains("culled") && text.contains("forced"), "{text}");
}

#[test]
fn bench_lua_and_transforms_print_their_figures() {
    let o = coal(&["bench", "lua", "--entities", "20", "--frames", "2"]);
    assert_exit(&o, 0, false);
    assert!(stdout(&o).contains("per entity"), "{}", output_text(&o));
    let o = coal(&["bench", "transforms", "--entities", "2000", "--depth", "8"]);
    assert_exit(&o, 0, false);
    let text = stdout(&o);
    assert!(text.contains("threads") || text.contains("thread"), "{text}");
}

#[test]
fn bench_hierarchy_prints_chain_siblings_and_their_ratio() {
    let o = coal(&["bench", "hierarchy", "--entities", "50", "--rounds", "1", "--size", "32x32"]);
    assert_exit(&o, 0, true);
    let text = stdout(&o);
    assert!(row(&text, "chain").len() > 10 && row(&text, "siblings").len() > 10, "{text}");
}

#[test]
fn bench_quality_has_a_control_row_of_the_defaults() {
    let dir = std::env::temp_dir().join(format!("coal-bench-control-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let o =
        coal(&["bench", "quality", "--size", "32x32", "--frames", "1", "--out-dir", dir.to_str().unwrap()]);
    assert_exit(&o, 0, true);
    let table = std::fs::read_to_string(dir.join("quality.md")).expect("quality.md");
    assert!(table.lines().any(|l| l.starts_with("| control | defaults |")), "{table}");
    assert!(table.lines().any(|l| l.starts_with("| control | defaults again |")), "{table}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bench_editor_runs_in_a_window() {
    let xvfb = common::Xvfb::start("800x600x24");
    let o = coal_command()
        .args(["bench", "editor", "--size", "640x400", "--frames", "2", "--idle-secs", "2"])
        .env("DISPLAY", &xvfb.display)
        .output()
        .expect("run coal bench editor");
    assert_exit(&o, 0, true);
    let text = stdout(&o);
    assert!(row(&text, "frame").contains("ms") && text.contains("UI ("), "{text}");
    let idle =
        text.lines().find(|l| l.starts_with("idle: ")).unwrap_or_else(|| panic!("no idle line:\n{text}"));
    let percent: f64 = idle["idle: ".len()..].split('%').next().unwrap().parse().expect("a CPU percentage");
    assert!(percent.is_finite() && percent >= 0.0, "{idle}");
    let seconds: f64 =
        idle.split(" over ").nth(1).and_then(|t| t.split(" s").next()).unwrap().parse().unwrap();
    assert!(seconds >= 2.0, "measured over at least the time asked for: {idle}");
}

#[test]
fn bench_record_prints_its_six_tables_scaled_down() {
    let o = coal(&["bench", "record", "--rounds", "1", "--scale", "1000"]);
    assert_exit(&o, 0, true);
    let text = stdout(&o);
    for table in [
        "1. recording floor",
        "2. worker threads",
        "3. granularity",
        "4. wgpu",
        "5. memory",
        "6. instanced",
        "headline:",
    ] {
        assert!(text.contains(table), "no '{table}' in:\n{text}");
    }
    // The instanced table's 10 copies: a call per copy and pass without instancing, one with.
    let row = |instancing: &str| {
        let prefix = format!("{instancing:>11}  ");
        text.lines()
            .find(|l| l.starts_with(&prefix))
            .unwrap_or_else(|| panic!("no {instancing} row:\n{text}"))
    };
    assert!(row("off").contains("shadow 0 10 (10), forward 10 (10)"), "{}", row("off"));
    assert!(row("on").contains("shadow 0 1 (10), forward 1 (10)"), "{}", row("on"));
    // One line gives the demo's transient memory with and without aliasing.
    let memory =
        text.lines().find(|l| l.contains("transient") && l.contains("aliased")).expect("memory line");
    let mib: Vec<f64> =
        (memory.split(" MiB").filter_map(|part| part.rsplit(' ').next()?.parse().ok())).collect();
    // Per frame unaliased and aliased, then in all and per frame slot.
    assert_eq!(mib.len(), 4, "{memory}");
    assert!(mib[1] > 0.0 && mib[1] <= mib[0], "aliased must not exceed unaliased: {memory}");
    // The slots share one set: in all, one frame's memory; per slot, half of it.
    assert!((mib[2] - mib[1]).abs() < 0.05 && (mib[3] - mib[1] / 2.0).abs() < 0.05, "{memory}");
}
