//! What a frame tells the panels and the tests that drive the window: the graph's passes and
//! timings, the shadow-map captures as the panel shows them, the JSON report, and screenshots.

use crate::files;
use crate::host::EditError;
use crate::ui::{Editor, FrameInfo, PassRow, ShadowCapture};
use coal_vk::renderer::Renderer;
use winit::dpi::PhysicalSize;

/// Writes a window screenshot as an opaque PNG at `path` (making its folder).
pub(crate) fn save_screenshot(
    path: &std::path::Path,
    shot: &coal_vk::readback::ReadbackImage,
) -> Result<(), EditError> {
    let mut rgba = shot.to_rgba8();
    for texel in rgba.chunks_exact_mut(4) {
        texel[3] = 255;
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| EditError::Io(format!("{}: {e}", dir.display())))?;
    }
    image::save_buffer(path, &rgba, shot.width, shot.height, image::ExtendedColorType::Rgba8)
        .map_err(|e| EditError::Io(format!("{}: {e}", path.display())))
}

pub(crate) fn fill_frame_info(
    info: &mut FrameInfo,
    plan: &coal_engine::plan::FramePlan,
    renderer: &Renderer,
) {
    let graph = &plan.graph;
    let name = |id| graph.resource_name(id).unwrap_or("?").to_string();
    info.passes = graph
        .passes
        .iter()
        .zip(&plan.lists)
        .map(|(p, l)| PassRow {
            name: p.name.clone(),
            reads: p.reads.iter().map(|(r, a)| format!("{} ({a:?})", name(*r))).collect(),
            writes: p.writes.iter().map(|(r, a)| format!("{} ({a:?})", name(*r))).collect(),
            barriers: p.barriers.len(),
            draws: l.draws,
        })
        .collect();
    info.culled = graph.culled.iter().map(|c| (c.name.clone(), c.reason.clone())).collect();
    info.gpu_ms = renderer.gpu_times().to_vec();
}

/// A shadow image (the sun's map or the atlas) as depth fractions of each face's near-to-far
/// range (what the panel shows), with each face's region labelled by its light.
pub(crate) fn capture(
    map: &coal_vk::renderer::ShadowMapReadback,
    scene: &coal_engine::frame::FrameScene,
) -> ShadowCapture {
    let (w, h) = (map.width as usize, map.height as usize);
    let mut depth = vec![f32::NAN; w * h];
    for region in &map.regions {
        let [x0, y0, rw, rh] = region.rect.map(|v| v as usize);
        let (near, far) = region.near_far;
        for y in y0..(y0 + rh).min(h) {
            for x in x0..(x0 + rw).min(w) {
                depth[y * w + x] = depth_fraction(map.depth[y * w + x], region.perspective, near, far);
            }
        }
    }
    // Shown at most 512 texels wide: each shown texel keeps the nearest depth of its block, so
    // thin casters stay visible, and the UI texture stays small (a 4096x4096 atlas would be a
    // 64 MB upload).
    let step = w.max(h).div_ceil(512).max(1);
    let (sw, sh) = (w.div_ceil(step), h.div_ceil(step));
    let mut shown = vec![f32::NAN; sw * sh];
    for (i, d) in depth.iter().enumerate() {
        let (x, y) = (i % w / step, i / w / step);
        let s = &mut shown[y * sw + x];
        if d.is_finite() && (s.is_nan() || *d < *s) {
            *s = *d;
        }
    }
    let regions = (map.regions.iter())
        .map(|r| {
            let kind =
                scene.lights.get(r.light).map_or_else(|| "light".to_string(), |l| format!("{:?}", l.kind));
            let face = if r.faces > 1 {
                format!(" {}", ["+x", "-x", "+y", "-y", "+z", "-z"][r.face % 6])
            } else {
                String::new()
            };
            let [x, y, rw, rh] = r.rect.map(|v| v as f32);
            let (fw, fh) = (map.width.max(1) as f32, map.height.max(1) as f32);
            (format!("light {} {kind}{face}", r.light), [x / fw, y / fh, (x + rw) / fw, (y + rh) / fh])
        })
        .collect();
    let lights = {
        let mut l: Vec<usize> = map.regions.iter().map(|r| r.light).collect();
        l.dedup();
        l.len()
    };
    let label = format!("{} ({w}x{h}, {lights} light{})", map.name, if lights == 1 { "" } else { "s" });
    ShadowCapture { label, width: sw, height: sh, depth: shown, regions }
}

/// A stored depth as a fraction of its projection's near-to-far range; NaN where nothing was
/// drawn (cleared to the far plane) or not finite.
fn depth_fraction(d: f32, perspective: bool, near: f32, far: f32) -> f32 {
    if !d.is_finite() || d >= 1.0 {
        return f32::NAN;
    }
    if perspective {
        let (n, f) = (near.max(1e-6), far.max(near * 1.0001));
        let z = n * f / (f - d.clamp(0.0, 1.0) * (f - n)).max(n);
        ((z - n) / (f - n)).clamp(0.0, 1.0)
    } else {
        d.clamp(0.0, 1.0)
    }
}

/// The lights with a region in the captured shadow images.
fn shadow_lights(captures: &[ShadowCapture]) -> usize {
    let mut labels: Vec<&str> = (captures.iter().flat_map(|c| &c.regions))
        .map(|(label, _)| label.split(' ').take(2).last().unwrap_or(""))
        .collect();
    labels.sort_unstable();
    labels.dedup();
    labels.len()
}

/// What the host knows that the editor's state does not, for the report.
pub(crate) struct HostFacts {
    /// The window's size.
    pub(crate) window: PhysicalSize<u32>,
    /// Frames drawn with the scene loaded.
    pub(crate) frames: u32,
    /// Live device objects.
    pub(crate) counts: Option<coal_vk::context::ResourceCounts>,
    /// No frame due and none scheduled.
    pub(crate) idle: bool,
}

/// The editor's state for tests that drive the window from outside: where the viewport is,
/// where each named entity appears in it, the selection and the undo depth, and whether the
/// editor is idle. `counts`: the device's live objects (`coal bench soak --editor` and
/// tests/soak.rs watch them for growth), written with the process's resident memory.
pub(crate) fn write_report(path: &std::path::Path, editor: &Editor, facts: &HostFacts) {
    let HostFacts { window, frames, counts, idle } = facts;
    let s = &editor.state;
    let rect = s.viewport_rect;
    let camera = s.camera.camera();
    let aspect = rect.width() / rect.height().max(1.0);
    let view_proj = camera.view_projection(aspect);
    let mut entities = Vec::new();
    for (e, name) in s.doc.scene.world.query::<&coal_engine::scene::Name>().iter() {
        let Some(world) = s.doc.world_transform(e) else { continue };
        let p = world.w_axis.truncate();
        let clip = view_proj * p.extend(1.0);
        let screen = (clip.w > 1e-6).then(|| {
            let ndc = clip.truncate() / clip.w;
            [
                rect.min.x + (ndc.x * 0.5 + 0.5) * rect.width(),
                rect.min.y + (ndc.y * 0.5 + 0.5) * rect.height(),
            ]
        });
        let bounds = s.doc.scene.world.get::<&coal_engine::scene::WorldBounds>(e).ok().map(|b| b.0);
        let centre = bounds.filter(|b| !b.is_empty()).map(|b| {
            let c = (b.min + b.max) * 0.5;
            let clip = view_proj * c.extend(1.0);
            let ndc = clip.truncate() / clip.w.max(1e-6);
            [
                rect.min.x + (ndc.x * 0.5 + 0.5) * rect.width(),
                rect.min.y + (ndc.y * 0.5 + 0.5) * rect.height(),
            ]
        });
        let intensity = s.doc.scene.world.get::<&coal_engine::scene::Light>(e).ok().map(|l| l.intensity);
        entities.push(format!(
            "{{\"name\":{:?},\"translation\":[{},{},{}],\"screen\":{},\"bounds_centre\":{},\"intensity\":{}}}",
            name.0,
            p.x,
            p.y,
            p.z,
            screen.map_or("null".into(), |s| format!("[{},{}]", s[0], s[1])),
            centre.map_or("null".into(), |s| format!("[{},{}]", s[0], s[1])),
            intensity.map_or("null".into(), |i| i.to_string()),
        ));
    }
    let name =
        |e: hecs::Entity| s.doc.scene.world.get::<&coal_engine::scene::Name>(e).ok().map(|n| n.0.clone());
    let selection = s.doc.selection.primary().and_then(name);
    let selected: Vec<String> =
        s.doc.selection.entities().iter().map(|&e| format!("{:?}", name(e).unwrap_or_default())).collect();
    // The last error lines, for tests that check what a failed reload said.
    let console = s.console.entries().iter().rev().filter(|e| e.level == crate::console::Level::Error);
    let mut errors: Vec<String> = console.take(8).map(|e| format!("{:?}", e.text)).collect();
    errors.reverse();
    let text = format!(
        "{{\"frames\":{frames},\"window\":[{},{}],\"pixels_per_point\":1,\"viewport\":[{},{},{},{}],\"selection\":{},\"selected\":[{}],\"undo\":{},\"undo_label\":{},\"dirty\":{},\"loading\":{},\"title\":{:?},\"modal\":{},\"widgets\":{{{}}},\"overflow\":{{{}}},\"entities\":[{}],\"camera\":{{\"eye\":[{},{},{}],\"target\":[{},{},{}],\"fly_speed\":{},\"orthographic\":{}}},\"shadow_captures\":{},\"shadow_maps\":{},\"shadow_lights\":{},\"idle\":{idle},\"reloads\":{},\"console_errors\":[{}],\"counts\":{},\"resident_bytes\":{}}}\n",
        window.width,
        window.height,
        rect.min.x,
        rect.min.y,
        rect.width(),
        rect.height(),
        selection.map_or("null".into(), |n| format!("{n:?}")),
        selected.join(","),
        s.doc.undo_len(),
        s.doc.undo_label().map_or("null".into(), |l| format!("{l:?}")),
        s.unsaved(),
        s.is_loading(),
        s.title(),
        s.modal_name().map_or("null".into(), |m| format!("{m:?}")),
        s.frame.widgets.iter().map(|(k, p)| format!("{k:?}:[{},{}]", p.x, p.y)).collect::<Vec<_>>().join(","),
        s.frame.overflow.iter().map(|(k, x)| format!("{k:?}:{x}")).collect::<Vec<_>>().join(","),
        entities.join(","),
        camera.eye.x,
        camera.eye.y,
        camera.eye.z,
        camera.target.x,
        camera.target.y,
        camera.target.z,
        s.camera.fly_speed,
        s.camera.orthographic,
        s.frame.shadow_generation,
        s.frame.shadow_maps.len(),
        shadow_lights(&s.frame.shadow_maps),
        s.reloads.to_json(),
        errors.join(","),
        counts.as_ref().map_or("null".into(), |c| c.to_json()),
        coal_vk::context::resident_bytes().map_or("null".into(), |b| b.to_string()),
    );
    let _ = files::write_atomic(path, text.as_bytes());
}
