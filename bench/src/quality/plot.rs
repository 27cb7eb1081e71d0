//! The time-against-error chart of `coal bench quality`, drawn with plotters into a PNG.
//!
//! Text needs a font: plotters' `ab_glyph` backend takes a TTF we read at run time, so nothing
//! links against fontconfig or freetype. Without a font file the chart is drawn without text.

use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// One knob's settings: its points are joined in the order given.
#[derive(Clone, Debug)]
pub struct Series {
    /// The legend entry (the knob).
    pub name: String,
    /// (x, y, label) of each setting.
    pub points: Vec<(f64, f64, String)>,
}

/// Fonts tried in turn when `COAL_PLOT_FONT` does not name one.
const FONT_CANDIDATES: [&str; 4] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/truetype/noto/NotoSans-Regular.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
];

/// The font the chart's text uses: `COAL_PLOT_FONT`, else the first of a few common TTFs.
pub fn default_font() -> Option<PathBuf> {
    if let Some(path) = std::env::var_os("COAL_PLOT_FONT") {
        return Some(PathBuf::from(path));
    }
    FONT_CANDIDATES.iter().map(PathBuf::from).find(|p| p.is_file())
}

/// Registers `path` as plotters' "sans-serif" once per process (plotters keeps fonts in a global
/// table borrowing `'static` bytes, so the file is leaked once); whether text can be drawn.
fn register(path: &Path) -> bool {
    static REGISTERED: OnceLock<Option<PathBuf>> = OnceLock::new();
    let done = REGISTERED.get_or_init(|| {
        let bytes = std::fs::read(path).ok()?;
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).ok()?;
        Some(path.to_owned())
    });
    done.is_some()
}

/// Distinct colours for up to eight series, then repeating.
const COLORS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// Axis range around `values` with a margin, never empty.
fn range(values: impl Iterator<Item = f64>, floor_zero: bool) -> std::ops::Range<f64> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if !lo.is_finite() {
        return 0.0..1.0;
    }
    let pad = ((hi - lo) * 0.08).max(hi.abs() * 0.02).max(1e-3);
    let lo = if floor_zero { 0.0 } else { lo - pad };
    lo..hi + pad
}

/// Draws `series` as `x_label` against `y_label` into a `size` PNG at `path`; returns whether
/// text was drawn (a font was found).
pub fn plot(
    path: &Path,
    size: (u32, u32),
    title: &str,
    (x_label, y_label): (&str, &str),
    series: &[Series],
    font: Option<&Path>,
) -> Result<bool, String> {
    let text = font.is_some_and(register);
    let mut pixels = vec![255u8; size.0 as usize * size.1 as usize * 3];
    draw(&mut pixels, size, title, (x_label, y_label), series, text).map_err(|e| format!("plot: {e}"))?;
    image::save_buffer(path, &pixels, size.0, size.1, image::ColorType::Rgb8)
        .map_err(|e| format!("{}: cannot write the plot: {e}", path.display()))?;
    Ok(text)
}

fn draw(
    pixels: &mut [u8],
    size: (u32, u32),
    title: &str,
    (x_label, y_label): (&str, &str),
    series: &[Series],
    text: bool,
) -> Result<(), Box<dyn std::error::Error>> {
    let root = BitMapBackend::with_buffer(pixels, size).into_drawing_area();
    root.fill(&WHITE)?;
    let all = || series.iter().flat_map(|s| s.points.iter());
    let xs = range(all().map(|p| p.0), false);
    let ys = range(all().map(|p| p.1), true);
    let mut builder = ChartBuilder::on(&root);
    builder.margin(20);
    if text {
        builder.caption(title, ("sans-serif", 22)).x_label_area_size(45).y_label_area_size(70);
    } else {
        builder.x_label_area_size(10).y_label_area_size(10);
    }
    let mut chart = builder.build_cartesian_2d(xs, ys)?;
    let mut mesh = chart.configure_mesh();
    mesh.light_line_style(RGBColor(235, 235, 235));
    if text {
        mesh.x_desc(x_label).y_desc(y_label).label_style(("sans-serif", 14));
    } else {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw()?;
    for (i, s) in series.iter().enumerate() {
        let color = COLORS[i % COLORS.len()];
        let line: Vec<(f64, f64)> = s.points.iter().map(|p| (p.0, p.1)).collect();
        let drawn = chart.draw_series(LineSeries::new(line.clone(), color.mix(0.6).stroke_width(1)))?;
        if text {
            drawn
                .label(s.name.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3)));
        }
        chart.draw_series(line.iter().map(|&p| Circle::new(p, 5, color.filled())))?;
        if text {
            let style = TextStyle::from(("sans-serif", 12)).color(&color);
            // Offset in pixels up and right of the point, so the label does not cover it.
            chart.draw_series(
                s.points
                    .iter()
                    .map(|p| EmptyElement::at((p.0, p.1)) + Text::new(p.2.clone(), (6, -16), style.clone())),
            )?;
        }
    }
    if text {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()?;
    }
    root.present()?;
    Ok(())
}
