//! `coal bench quality`: what accuracy costs. For each quality knob, every setting renders the
//! scene; its GPU time per pass (timestamp queries, median over frames) is set against the error
//! of its image from the knob's reference (FLIP mean and PSNR). Writes `quality.md` (the table)
//! and `quality.png` (time against error, one series per knob).

pub mod metrics;
pub mod plot;

use crate::session::Session;
use crate::trace::{fmt_ms, rounds, RunStats, Trace};
use coal_engine::settings::{RenderSettings, SETTING_KEYS};
use coal_runtime::headless::load_scene;
use coal_runtime::CliError;
use image::RgbaImage;
use metrics::{compare, ImageError};
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::PathBuf;

/// What `coal bench quality` was asked to do.
#[derive(Clone, Debug)]
pub struct QualityOptions {
    /// The scene file; the demo scene when `None`.
    pub scene: Option<PathBuf>,
    /// Where `quality.md` and `quality.png` go.
    pub out_dir: PathBuf,
    /// Image size.
    pub size: (u32, u32),
    /// Timed frames per setting.
    pub frames: u32,
    /// Frames rendered before timing starts, per setting.
    pub warmup: u32,
}

impl Default for QualityOptions {
    fn default() -> Self {
        QualityOptions { scene: None, out_dir: PathBuf::from("."), size: (640, 360), frames: 20, warmup: 3 }
    }
}

/// Timed frames per round: every setting renders this many in turn, then the next round starts
/// (see [`rounds`]).
pub const ROUND_FRAMES: u32 = 5;

/// One quality knob: the settings it is tried at and the image they are judged against.
#[derive(Clone, Debug)]
pub struct Knob {
    /// Its name in the table and the plot's legend.
    pub name: &'static str,
    /// (label, `--set` assignments) of each setting, cheapest first.
    pub settings: Vec<(String, Vec<String>)>,
    /// The assignments of the reference image (the most accurate the knob can do).
    pub reference: Vec<String>,
    /// The reference as the table's notes show it.
    pub reference_label: &'static str,
    /// The lights the scene is given for this knob (`None`: its own), for knobs that only show
    /// with many lights.
    pub lights: Option<usize>,
}

/// Lights the scene is given for the light-culling knob: enough that culling pays.
pub const MANY_LIGHTS: usize = 256;

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

fn knob(name: &'static str, key: &str, values: &[&str], reference: &[&str], label: &'static str) -> Knob {
    Knob {
        name,
        settings: values.iter().map(|v| (v.to_string(), vec![format!("{key}={v}")])).collect(),
        reference: strings(reference),
        reference_label: label,
        lights: None,
    }
}

/// Whether the settings know a global light model yet (`light_model=pbr|blinn_phong`).
pub fn has_light_model_setting() -> bool {
    SETTING_KEYS.contains("light_model=")
}

/// The knobs measured, each of its other settings at the defaults.
pub fn knobs() -> Vec<Knob> {
    let best_shadows = ["shadow_size=4096", "shadow_filter=pcss", "shadow_atlas_size=8192"];
    let mut knobs = vec![
        knob(
            "shadow map size",
            "shadow_size",
            &["512", "1024", "2048", "4096"],
            &best_shadows,
            "4096 + pcss (atlas 8192)",
        ),
        knob(
            "shadow filter",
            "shadow_filter",
            &coal_engine::scene::ShadowFilter::ALL.map(|f| f.name()),
            &best_shadows,
            "4096 + pcss (atlas 8192)",
        ),
        knob(
            "shadow atlas size",
            "shadow_atlas_size",
            &["1024", "2048", "4096", "8192"],
            &["shadow_atlas_size=8192"],
            "8192",
        ),
        knob("bloom levels", "bloom_levels", &["0", "1", "2", "3", "4", "5", "6"], &["bloom_levels=6"], "6"),
    ];
    if has_light_model_setting() {
        knobs.push(knob("light model", "light_model", &["blinn_phong", "pbr"], &["light_model=pbr"], "pbr"));
    }
    knobs.push(knob("render path", "path", &["forward", "deferred"], &["path=forward"], "forward"));
    knobs.push(knob(
        "energy compensation",
        "energy_compensation",
        &["off", "on"],
        &["energy_compensation=on"],
        "on",
    ));
    knobs.push(Knob {
        lights: Some(MANY_LIGHTS),
        ..knob(
            "light clusters (256 lights)",
            "light_clusters",
            &["4x3x8", "8x5x12", "16x9x24", "32x18x48", "64x36x64", "off"],
            &["light_clusters=off"],
            "no culling (every light at every pixel)",
        )
    });
    // The defaults twice: the same image, so the difference between the two rows' times is the
    // timing noise of this sitting, to read the other rows' differences against.
    knobs.push(Knob {
        name: "control",
        settings: vec![("defaults".into(), Vec::new()), ("defaults again".into(), Vec::new())],
        reference: Vec::new(),
        reference_label: "the defaults (the control rows measure timing noise, not error)",
        lights: None,
    });
    knobs
}

/// One measured setting.
#[derive(Clone, Debug)]
pub struct QualityRow {
    /// The knob's name.
    pub knob: &'static str,
    /// The setting's label.
    pub setting: String,
    /// Its GPU times.
    pub stats: RunStats,
    /// Its image's error against the knob's reference.
    pub error: ImageError,
}

/// Today's date (UTC) as YYYY-MM-DD, from the system clock.
pub fn today() -> String {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
    civil_date((secs / 86_400) as i64)
}

/// The proleptic Gregorian date of a day count since 1970-01-01 (eras of 400 years, so leap
/// years fall out of the arithmetic).
fn civil_date(days: i64) -> String {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02}")
}

fn to_image(image: &coal_vk::readback::ReadbackImage) -> Result<RgbaImage, CliError> {
    RgbaImage::from_raw(image.width, image.height, image.to_rgba8())
        .ok_or_else(|| CliError::Input("the rendered image has the wrong size".into()))
}

/// `coal bench quality`: measures every knob, writes `quality.md` and `quality.png` into the
/// output folder, and returns the markdown.
pub fn quality(options: &QualityOptions) -> Result<String, CliError> {
    let mut scene = load_scene(None, options.scene.as_deref())?;
    for w in &scene.warnings {
        eprintln!("warning: {w}");
    }
    std::fs::create_dir_all(&options.out_dir).map_err(|e| {
        CliError::Input(format!("{}: cannot create the folder: {e}", options.out_dir.display()))
    })?;
    let mut session = Session::new(&scene, options.size)?;
    let device = session.device_name();
    let knobs = knobs();
    // Every (knob, setting) in table order.
    let configs: Vec<(&Knob, &String, &Vec<String>)> =
        knobs.iter().flat_map(|k| k.settings.iter().map(move |(label, set)| (k, label, set))).collect();
    let mut traces: Vec<Vec<(Trace, usize)>> = vec![Vec::new(); configs.len()];
    // Images by the lights the scene had and the settings.
    let mut images: HashMap<(Option<usize>, Vec<String>), RgbaImage> = HashMap::new();
    let started = std::time::Instant::now();
    // The knobs of one light count measure together, round by round; then the next count.
    let mut phases: Vec<Option<usize>> = knobs.iter().map(|k| k.lights).collect();
    phases.dedup();
    for phase in phases {
        match phase {
            Some(count) => crate::frame::lights::set_light_count(&mut scene, count),
            None => crate::frame::lights::restore_lights(&mut scene),
        }
        let in_phase: Vec<usize> = (0..configs.len()).filter(|&i| configs[i].0.lights == phase).collect();
        let rounds = rounds(options.frames, ROUND_FRAMES);
        for (round, &frames) in rounds.iter().enumerate() {
            for (n, &i) in in_phase.iter().enumerate() {
                let (knob, label, set) = configs[i];
                eprint!(
                    "[round {}/{}, {}/{}] {} {label}: ",
                    round + 1,
                    rounds.len(),
                    n + 1,
                    in_phase.len(),
                    knob.name
                );
                // The scene stays still (dt 0), so every setting renders the same instant.
                let trace = session.run(&mut scene, &settings(set)?, options.warmup, frames, 0.0)?;
                let stats = RunStats::from_trace(&trace, frames as usize, |_| None);
                eprintln!(
                    "{} GPU ms ({:.0} s so far)",
                    fmt_ms(stats.gpu_total_ms),
                    started.elapsed().as_secs_f64()
                );
                traces[i].push((trace, frames as usize));
                if round == 0 {
                    images.insert((phase, set.clone()), to_image(&session.read()?)?);
                }
            }
        }
        for knob in knobs.iter().filter(|k| k.lights == phase) {
            if let std::collections::hash_map::Entry::Vacant(slot) =
                images.entry((phase, knob.reference.clone()))
            {
                eprintln!("reference of {}: {}", knob.name, knob.reference.join(" "));
                session.run(&mut scene, &settings(&knob.reference)?, 0, 1, 0.0)?;
                slot.insert(to_image(&session.read()?)?);
            }
        }
    }
    session.close()?;
    let rows: Vec<QualityRow> = configs
        .iter()
        .zip(&traces)
        .map(|((knob, label, set), traces)| QualityRow {
            knob: knob.name,
            setting: (*label).clone(),
            stats: RunStats::from_rounds(traces, |_| None),
            error: compare(
                &images[&(knob.lights, knob.reference.clone())],
                &images[&(knob.lights, (*set).clone())],
            ),
        })
        .collect();
    let markdown = markdown(options, &device, &knobs, &rows);
    let md_path = options.out_dir.join("quality.md");
    std::fs::write(&md_path, &markdown)
        .map_err(|e| CliError::Input(format!("{}: cannot write the table: {e}", md_path.display())))?;
    let png_path = options.out_dir.join("quality.png");
    let series: Vec<plot::Series> = knobs
        .iter()
        .map(|k| plot::Series {
            name: k.name.to_owned(),
            points: rows
                .iter()
                .filter(|r| r.knob == k.name)
                .map(|r| (r.stats.gpu_total_ms, r.error.flip_mean, r.setting.clone()))
                .collect(),
        })
        .collect();
    let title = format!("What accuracy costs ({}x{}, {device})", options.size.0, options.size.1);
    let font = plot::default_font();
    let text = plot::plot(
        &png_path,
        (1200, 800),
        &title,
        ("total GPU ms per frame", "FLIP mean against the knob's reference"),
        &series,
        font.as_deref(),
    )
    .map_err(CliError::Input)?;
    if !text {
        eprintln!("warning: no font found (set COAL_PLOT_FONT to a TTF file); the plot has no text");
    }
    eprintln!("wrote {} and {}", md_path.display(), png_path.display());
    Ok(markdown)
}

/// A row's settings, on top of `shadow_cache=off`: every frame renders its shadow faces, as
/// frames whose casters move do, so the shadow knobs' rows time their maps' rendering.
fn settings(set: &[String]) -> Result<RenderSettings, CliError> {
    let all: Vec<&str> = std::iter::once("shadow_cache=off").chain(set.iter().map(String::as_str)).collect();
    RenderSettings::from_assignments(&all).map_err(|e| CliError::Input(e.to_string()))
}

fn markdown(options: &QualityOptions, device: &str, knobs: &[Knob], rows: &[QualityRow]) -> String {
    let scene = options.scene.as_ref().map_or("the demo scene".to_owned(), |p| p.display().to_string());
    let mut out = String::from("# What accuracy costs\n\n");
    let _ = writeln!(
        out,
        "Made by `coal bench quality` on {device}, {}x{}, {}, from {scene}. Each row changes one setting \
         from the defaults; the light-cluster rows give the scene {MANY_LIGHTS} lights first (its own, then \
         point lights spread over its ground, as `coal bench frame` does). Every row has `shadow_cache=off`: \
         each frame renders its shadow maps, as one whose casters move does.\n",
        options.size.0,
        options.size.1,
        today()
    );
    let _ = writeln!(
        out,
        "Time per pass: the median GPU time of each pass (timestamp queries) over {} frames, taken in \
         rounds of up to {ROUND_FRAMES} frames (each after {} warm-up frames) that go through every setting \
         in turn; `bloom` sums its chain's passes and `shadow N` a point light's cube faces. Total GPU ms: \
         the median over frames of each frame's sum of all its passes (not the sum of the pass medians), \
         with the range of the rounds' medians in brackets; the two `control` rows repeat the defaults, so \
         their difference is this sitting's timing noise. \
         FLIP mean (NVIDIA FLIP at 67 pixels per degree) and PSNR (8-bit sRGB RGB; inf: identical) \
         compare the setting's image with the knob's reference.\n",
        options.frames, options.warmup
    );
    out += "| knob | setting | time per pass (GPU ms) | total GPU ms | FLIP mean | PSNR dB |\n";
    out += "|---|---|---|---|---|---|\n";
    for r in rows {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} ({}-{}) | {:.4} | {} |",
            r.knob,
            r.setting,
            r.stats.compact_passes(),
            fmt_ms(r.stats.gpu_total_ms),
            fmt_ms(r.stats.gpu_rounds.min),
            fmt_ms(r.stats.gpu_rounds.max),
            r.error.flip_mean,
            r.error.psnr_text()
        );
    }
    out += "\nReferences: ";
    out += &knobs.iter().map(|k| format!("{}: {}", k.name, k.reference_label)).collect::<Vec<_>>().join("; ");
    out += ".\n";
    if !has_light_model_setting() {
        out +=
            "\nNot measured: the light model (GGX against Blinn-Phong), which has no render setting yet.\n";
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn civil_dates() {
        assert_eq!(civil_date(0), "1970-01-01");
        assert_eq!(civil_date(11_016), "2000-02-29");
        assert_eq!(civil_date(20_435), "2025-12-13");
    }

    #[test]
    fn every_knob_setting_is_a_valid_assignment() {
        for k in knobs() {
            RenderSettings::from_assignments(&k.reference).unwrap();
            for (_, set) in &k.settings {
                RenderSettings::from_assignments(set).unwrap();
            }
        }
    }
}
