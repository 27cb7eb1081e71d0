//! `coal bench quality`: its image comparison on tiny images, its plot without a font, and the
//! command end to end at a tiny size under the validation layer. No timing is asserted.

use coal::bench_quality::metrics::{compare, psnr};
use coal::bench_quality::plot::{plot, Series};
use image::{GenericImageView, Rgba, RgbaImage};
use std::path::PathBuf;
use std::process::Command;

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

fn coal(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_coal"))
        .args(args)
        .env("COAL_VALIDATION", "1")
        .output()
        .expect("run coal")
}

#[test]
fn missing_scene_file_exits_2_naming_it() {
    let o = coal(&["bench", "quality", "--scene", "no/such.scene.ron", "--out-dir", "/tmp"]);
    assert_eq!(o.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&o.stderr);
    let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error:")).collect();
    assert_eq!(errors.len(), 1, "{stderr}");
    assert!(errors[0].contains("no/such.scene.ron"), "{}", errors[0]);
}

#[test]
fn bench_quality_writes_a_table_row_per_setting_and_a_plot() {
    let dir = temp_dir("e2e");
    let o =
        coal(&["bench", "quality", "--size", "32x32", "--frames", "1", "--out-dir", dir.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("validation on, 0 messages"), "{stderr}");
    let table = std::fs::read_to_string(dir.join("quality.md")).expect("quality.md");
    let rows: Vec<&str> = table.lines().filter(|l| l.starts_with("| ") && !l.starts_with("| knob")).collect();
    let knobs = coal::bench_quality::knobs();
    assert_eq!(rows.len(), knobs.iter().map(|k| k.settings.len()).sum::<usize>(), "{table}");
    for knob in &knobs {
        for (setting, _) in &knob.settings {
            let prefix = format!("| {} | {setting} |", knob.name);
            assert!(rows.iter().any(|r| r.starts_with(&prefix)), "no row {prefix} in\n{table}");
        }
    }
    // The reference settings are exact: their own rows compare equal to themselves.
    assert!(rows.iter().any(|r| r.starts_with("| bloom levels | 6 |") && r.ends_with("| 0.0000 | inf |")));
    let plot = image::open(dir.join("quality.png")).expect("quality.png");
    assert!(plot.width() > 0 && plot.height() > 0);
}
