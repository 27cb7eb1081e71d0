//! What the frame's passes declare per scene: the passes each scene calls for, and the shadow
//! views (GPU-free: planning needs no device).

use super::*;
use coal_engine::camera::Camera;
use coal_engine::frame::{DrawItem, FrameLight, MaterialId, MeshId};
use coal_engine::graph::{Access, Format, LoadOp, PassType, PriorUse, StoreOp};
use coal_engine::math::Aabb;
use coal_engine::plan::{
    cube_face_axes, shadow_view_alone, LightLoop, OutputKind, ShadowView, UiOutput, Uploads,
};
use coal_engine::scene::{LightKind, ShadowFilter};
use coal_engine::settings::RenderPath;
use glam::{Mat4, Vec2, Vec3, Vec4};

pub(in crate::renderer) fn draw(at: Vec3, casts: bool) -> DrawItem {
    DrawItem {
        mesh: MeshId(0),
        material: MaterialId(0),
        world: Mat4::from_translation(at),
        world_aabb: Aabb::new(at - Vec3::splat(0.5), at + Vec3::splat(0.5)),
        casts_shadows: casts,
        receives_shadows: true,
        transparent: false,
        emission_target: false,
        alpha_masked: false,
        entity: None,
    }
}

pub(in crate::renderer) fn sun(casts: bool) -> FrameLight {
    FrameLight { casts_shadows: casts, ..FrameLight::directional(Vec3::new(0.3, -1.0, 0.2), Vec3::ONE, 2.0) }
}

fn spot_at(position: Vec3, direction: Vec3) -> FrameLight {
    FrameLight {
        kind: LightKind::Spot,
        position,
        direction: direction.normalize(),
        range: 10.0,
        cos_inner: 0.3f32.cos(),
        cos_outer: 0.4f32.cos(),
        casts_shadows: true,
        ..FrameLight::directional(Vec3::NEG_Y, Vec3::ONE, 5.0)
    }
}

pub(in crate::renderer) fn scene(lights: Vec<FrameLight>, draws: Vec<DrawItem>) -> FrameScene {
    FrameScene {
        camera: Camera {
            eye: Vec3::new(0.0, 2.0, 8.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y: 0.8,
            near: 0.1,
            orthographic: false,
        },
        lights,
        sky_ambient: Vec3::splat(0.1),
        ground_ambient: Vec3::splat(0.05),
        background: Vec3::ZERO,
        skybox: false,
        draws,
    }
}

pub(in crate::renderer) const HEADLESS: OutputDesc = OutputDesc {
    width: 256,
    height: 256,
    format: Format::Rgba8Srgb,
    kind: OutputKind::Readback,
    uploads: Uploads { meshes: 0, textures: 0 },
};

fn passes(frame: &FrameScene, settings: &[&str], output: OutputDesc) -> Vec<String> {
    let settings = RenderSettings::from_assignments(settings).unwrap();
    plan_frame(frame, &settings, output).unwrap().graph.pass_names().into_iter().map(String::from).collect()
}

#[test]
fn shadowed_scene_with_bloom_has_every_pass_in_order() {
    let frame = scene(vec![sun(true)], vec![draw(Vec3::ZERO, true), draw(Vec3::X * 2.0, true)]);
    assert_eq!(
        passes(&frame, &["bloom_levels=3"], HEADLESS),
        [
            "shadow 0",
            "forward",
            "bloom bright",
            "bloom down 1",
            "bloom down 2",
            "bloom up 1",
            "bloom up 0",
            "tonemap",
            "readback"
        ]
    );
}

#[test]
fn shadows_off_means_no_shadow_pass() {
    let frame = scene(vec![sun(true)], vec![draw(Vec3::ZERO, true)]);
    assert_eq!(passes(&frame, &["shadows=off", "bloom=off"], HEADLESS), ["forward", "tonemap", "readback"]);
}

#[test]
fn light_that_casts_no_shadows_gets_no_shadow_pass() {
    let frame = scene(vec![sun(false), spot_at(Vec3::Y * 4.0, Vec3::NEG_Y)], vec![draw(Vec3::ZERO, true)]);
    let mut spot_off = frame.clone();
    spot_off.lights[1].casts_shadows = false;
    assert_eq!(passes(&spot_off, &["bloom=off"], HEADLESS), ["forward", "tonemap", "readback"]);
    assert_eq!(passes(&frame, &["bloom=off"], HEADLESS), ["shadow 0", "forward", "tonemap", "readback"]);
}

#[test]
fn spot_light_without_casters_in_its_cone_has_no_shadow_pass() {
    // Aimed away from the only object, and the object casts anyway.
    let away = scene(vec![spot_at(Vec3::Y * 4.0, Vec3::Y)], vec![draw(Vec3::ZERO, true)]);
    assert_eq!(passes(&away, &["bloom=off"], HEADLESS), ["forward", "tonemap", "readback"]);
    // Aimed at an object that does not cast.
    let non_caster = scene(vec![spot_at(Vec3::Y * 4.0, Vec3::NEG_Y)], vec![draw(Vec3::ZERO, false)]);
    assert_eq!(passes(&non_caster, &["bloom=off"], HEADLESS), ["forward", "tonemap", "readback"]);
}

#[test]
fn bloom_off_or_zero_strength_has_no_bloom_pass() {
    let frame = scene(vec![sun(false)], vec![draw(Vec3::ZERO, true)]);
    assert_eq!(passes(&frame, &["bloom=off"], HEADLESS), ["forward", "tonemap", "readback"]);
    assert_eq!(passes(&frame, &["bloom_intensity=0"], HEADLESS), ["forward", "tonemap", "readback"]);
}

#[test]
fn blur_and_grayscale_exist_only_when_asked_for() {
    let frame = scene(vec![sun(false)], vec![draw(Vec3::ZERO, true)]);
    assert_eq!(passes(&frame, &["bloom=off"], HEADLESS), ["forward", "tonemap", "readback"]);
    assert_eq!(
        passes(&frame, &["bloom=off", "blur=2", "grayscale=on"], HEADLESS),
        ["forward", "blur horizontal", "blur vertical", "grayscale", "tonemap", "readback"]
    );
}

#[test]
fn the_ground_grid_exists_only_when_asked_for_and_reads_the_depth_before_tonemapping() {
    let frame = scene(vec![sun(false)], vec![draw(Vec3::ZERO, true)]);
    assert_eq!(passes(&frame, &["bloom=off", "grid=off"], HEADLESS), ["forward", "tonemap", "readback"]);
    assert_eq!(
        passes(&frame, &["bloom=off", "grid=on"], HEADLESS),
        ["forward", "grid", "tonemap", "readback"]
    );
    let plan =
        plan_frame(&frame, &RenderSettings::from_assignments(&["grid=on"]).unwrap(), HEADLESS).unwrap();
    let grid = plan.graph.passes.iter().find(|p| p.name == "grid").unwrap();
    let read: Vec<&str> = grid.reads.iter().filter_map(|(id, _)| plan.graph.resource_name(*id)).collect();
    assert!(read.contains(&"depth"), "{read:?}");
}

#[test]
fn sky_pass_exists_only_when_on_and_draws_over_the_lit_image() {
    let frame = scene(vec![sun(false)], vec![draw(Vec3::ZERO, true)]);
    assert_eq!(passes(&frame, &["bloom=off"], HEADLESS), ["forward", "tonemap", "readback"]);
    assert_eq!(passes(&frame, &["bloom=off", "sky=on"], HEADLESS), ["forward", "sky", "tonemap", "readback"]);
    assert_eq!(
        passes(&frame, &["bloom=off", "sky=on", "path=deferred"], HEADLESS),
        ["gbuffer", "lighting", "sky", "tonemap", "readback"]
    );
}

#[test]
fn window_output_presents_instead_of_reading_back() {
    let frame = scene(vec![sun(false)], vec![draw(Vec3::ZERO, true)]);
    let window = OutputDesc { format: Format::Bgra8Srgb, kind: OutputKind::Present, ..HEADLESS };
    assert_eq!(passes(&frame, &["bloom=off"], window), ["forward", "tonemap", "present"]);
}

fn editor(uploads: u32, screenshot: bool) -> OutputDesc {
    let ui = UiOutput { format: Format::Bgra8Srgb, uploads, screenshot };
    OutputDesc { kind: OutputKind::Ui(ui), ..HEADLESS }
}

#[test]
fn editor_frame_draws_the_ui_over_the_viewport_onto_the_window_and_presents_it() {
    let frame = scene(vec![sun(false)], vec![draw(Vec3::ZERO, true)]);
    assert_eq!(passes(&frame, &["bloom=off"], editor(0, false)), ["forward", "tonemap", "ui", "present"]);
    let plan = plan_frame(&frame, &RenderSettings::default(), editor(0, false)).unwrap();
    let graph = &plan.graph;
    let ui = graph.passes.iter().find(|p| p.kind.is(&UI)).unwrap();
    let name = |id| graph.resource_name(id).unwrap();
    assert_eq!(
        ui.reads.iter().map(|(id, a)| (name(*id), *a)).collect::<Vec<_>>(),
        [("viewport", Access::Sampled)]
    );
    assert_eq!(
        ui.writes.iter().map(|(id, a)| (name(*id), *a)).collect::<Vec<_>>(),
        [("window", Access::ColorAttachment)]
    );
    // The window is cleared (the UI's first writer), and kept for the present.
    assert!(matches!(ui.attachments[0].load, LoadOp::Clear(_)));
    assert_eq!(ui.attachments[0].store, StoreOp::Store);
}

#[test]
fn ui_texture_updates_are_a_transfer_pass_before_the_ui_pass_that_samples_them() {
    let frame = scene(vec![sun(false)], vec![draw(Vec3::ZERO, true)]);
    assert_eq!(
        passes(&frame, &["bloom=off"], editor(2, false)),
        ["forward", "tonemap", "ui uploads", "ui", "present"]
    );
    let plan = plan_frame(&frame, &RenderSettings::default(), editor(2, false)).unwrap();
    let graph = &plan.graph;
    let upload = graph.passes.iter().find(|p| p.kind.is(&UI_UPLOAD)).unwrap();
    assert_eq!(upload.pass_type, PassType::Transfer);
    assert_eq!(upload.writes.len(), 2);
    let ui = graph.passes.iter().find(|p| p.kind.is(&UI)).unwrap();
    for (texture, _) in &upload.writes {
        assert!(ui.reads.contains(&(*texture, Access::Sampled)));
        // The UI pass waits for the upload's write in its fragment shader.
        let barrier = ui.barriers.iter().find(|b| b.resource == *texture).unwrap();
        assert_eq!((barrier.from, barrier.to), (Some(Access::TransferDst), Access::Sampled));
    }
}

#[test]
fn scene_uploads_come_before_every_drawing_pass_and_only_in_frames_that_upload() {
    let frame = scene(vec![sun(true)], vec![draw(Vec3::ZERO, true)]);
    let steady = passes(&frame, &[], HEADLESS);
    assert!(!steady.iter().any(|p| p.starts_with("scene")), "{steady:?}");
    let uploading = OutputDesc { uploads: Uploads { meshes: 2, textures: 3 }, ..HEADLESS };
    let plan = plan_frame(&frame, &RenderSettings::default(), uploading).unwrap();
    let names = plan.graph.pass_names();
    assert_eq!(names[..2], ["scene uploads", "scene resident"]);
    assert_eq!(names[2..], steady, "the rest of the frame is unchanged");
    let (upload, resident) = (&plan.graph.passes[0], &plan.graph.passes[1]);
    assert_eq!(upload.pass_type, PassType::Transfer);
    let uploads = &plan.uploads;
    assert_eq!((uploads.meshes.len(), uploads.textures.len()), (2, 3));
    // Every later draw may read the meshes and sample the textures: the barriers wait for the copies.
    let reads = uploads.meshes.iter().flatten().map(|b| (b, Access::VertexInput));
    for (id, access) in reads.chain(uploads.textures.iter().map(|t| (t, Access::Sampled))) {
        assert!(upload.writes.contains(&(*id, Access::TransferDst)));
        let barrier = resident.barriers.iter().find(|b| b.resource == *id).unwrap();
        assert_eq!((barrier.from, barrier.to), (Some(Access::TransferDst), access));
    }
}

#[test]
fn a_screenshot_copies_the_finished_window_before_the_present() {
    let frame = scene(vec![sun(false)], vec![draw(Vec3::ZERO, true)]);
    assert_eq!(
        passes(&frame, &["bloom=off"], editor(0, true)),
        ["forward", "tonemap", "ui", "screenshot", "screenshot readback", "present"]
    );
}

#[test]
fn deferred_path_has_gbuffer_and_lighting_instead_of_forward() {
    let frame = scene(vec![sun(true)], vec![draw(Vec3::ZERO, true)]);
    assert_eq!(
        passes(&frame, &["path=deferred", "bloom=off"], HEADLESS),
        ["shadow 0", "gbuffer", "lighting", "tonemap", "readback"]
    );
}

#[test]
fn one_directional_light_casts_and_the_graph_names_the_others() {
    let lights = (0..3).map(|_| sun(true)).collect();
    let frame = scene(lights, vec![draw(Vec3::ZERO, true)]);
    let plan = plan_frame(&frame, &RenderSettings::default(), HEADLESS).unwrap();
    assert_eq!(plan.shadow_views.len(), 1);
    assert_eq!(plan.shadow_views[0].light, 0);
    let culled: Vec<(&str, &str)> = plan
        .graph
        .culled
        .iter()
        .filter(|c| c.kind.is(&SHADOW))
        .map(|c| (c.name.as_str(), c.reason.as_str()))
        .collect();
    assert_eq!(culled.len(), 2, "{culled:?}");
    assert_eq!(culled[0].0, "shadow (light 1)");
    assert!(culled[1].1.contains("only one directional light casts a shadow (light 0 does)"), "{culled:?}");
}

#[test]
fn shadow_casting_lights_without_a_view_are_named_with_the_reason() {
    // A spot light far behind the camera, one aimed away from every caster, and one that sees
    // the caster: only the last renders, the others have a line each.
    let lights = vec![
        spot_at(Vec3::new(0.0, 3.0, 60.0), Vec3::NEG_Y),
        spot_at(Vec3::X * 2.0, Vec3::X),
        spot_at(Vec3::Y * 4.0, Vec3::NEG_Y),
    ];
    let frame = scene(lights, vec![draw(Vec3::ZERO, true)]);
    let plan = plan_frame(&frame, &RenderSettings::default(), HEADLESS).unwrap();
    assert_eq!(plan.shadow_views.iter().map(|v| v.light).collect::<Vec<_>>(), [2]);
    let lines: Vec<String> = (plan.graph.culled.iter())
        .filter(|c| c.kind.is(&SHADOW))
        .map(|c| format!("{}: {}", c.name, c.reason))
        .collect();
    assert_eq!(
        lines,
        [
            "shadow (light 0): light 0 lights nothing in view",
            "shadow (light 1): no shadow caster in light 1's view"
        ]
    );
}

#[test]
fn sixteen_spot_lights_get_sixteen_disjoint_regions_of_the_atlas() {
    let lights = (0..16)
        .map(|i| {
            let a = i as f32 * std::f32::consts::TAU / 16.0;
            let at = Vec3::new(3.0 * a.cos(), 2.0, 3.0 * a.sin());
            spot_at(at, (Vec3::ZERO - at).normalize())
        })
        .collect();
    let frame = scene(lights, vec![draw(Vec3::ZERO, true)]);
    for atlas in ["shadow_atlas_size=4096", "shadow_atlas_size=1024"] {
        let plan =
            plan_frame(&frame, &RenderSettings::from_assignments(&[atlas]).unwrap(), HEADLESS).unwrap();
        assert_eq!(plan.shadow_views.len(), 16, "{atlas}");
        let regions: Vec<[u32; 4]> = plan.shadow_views.iter().map(|v| v.faces[0].viewport).collect();
        for (i, a) in regions.iter().enumerate() {
            for b in &regions[i + 1..] {
                let apart =
                    a[0] + a[2] <= b[0] || b[0] + b[2] <= a[0] || a[1] + a[3] <= b[1] || b[1] + b[3] <= a[1];
                assert!(apart, "{atlas}: {a:?} and {b:?} overlap");
            }
        }
        assert!(plan.shadow_maps.atlas.is_some() && plan.shadow_maps.sun.is_none());
    }
}

#[test]
fn display_lists_match_their_passes_and_cull_per_frustum() {
    // One object far outside the camera's view, behind it.
    let frame = scene(vec![sun(true)], vec![draw(Vec3::ZERO, true), draw(Vec3::new(0.0, 0.0, 30.0), true)]);
    let plan =
        plan_frame(&frame, &RenderSettings::from_assignments(&["bloom=off"]).unwrap(), HEADLESS).unwrap();
    assert_eq!(plan.lists.len(), plan.graph.passes.len());
    for (list, pass) in plan.lists.iter().zip(&plan.graph.passes) {
        assert_eq!(list.pass, pass.name);
    }
    // The sun's map covers what the camera sees: the object behind it casts nowhere visible.
    assert_eq!((plan.lists[0].draws, plan.lists[0].culled), (1, 1), "the sun's map fits the view");
    assert_eq!((plan.lists[1].draws, plan.lists[1].culled), (1, 1), "the camera culls the far object");
}

#[test]
fn shadow_views_are_finite_for_lights_looking_straight_down() {
    let down = FrameLight { casts_shadows: true, ..FrameLight::directional(Vec3::NEG_Y, Vec3::ONE, 1.0) };
    let bounds = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
    let camera = scene(vec![], vec![]).camera;
    let settings = RenderSettings::default();
    let view = shadow_view_alone(0, &down, &bounds, &camera, 1.0, &settings).unwrap();
    assert!(view.clip_from_world().is_finite());
    let spot = spot_at(Vec3::Y * 3.0, Vec3::NEG_Y);
    assert!(shadow_view_alone(0, &spot, &bounds, &camera, 1.0, &settings)
        .unwrap()
        .clip_from_world()
        .is_finite());
}

fn point_at(position: Vec3) -> FrameLight {
    FrameLight { kind: LightKind::Point, position, range: 10.0, ..spot_at(position, Vec3::NEG_Y) }
}

#[test]
fn point_light_renders_only_the_cube_faces_that_see_a_caster() {
    // The caster lies below the light: only the -Y face sees it.
    let frame = scene(vec![point_at(Vec3::Y * 3.0)], vec![draw(Vec3::ZERO, true)]);
    assert_eq!(passes(&frame, &["bloom=off"], HEADLESS), ["shadow 0 -y", "forward", "tonemap", "readback"]);
    // Casters all around: six faces, six square regions of the atlas.
    let around = [Vec3::X, Vec3::NEG_X, Vec3::Y, Vec3::NEG_Y, Vec3::Z, Vec3::NEG_Z]
        .map(|d| draw(d * 3.0, true))
        .to_vec();
    let frame = scene(vec![point_at(Vec3::ZERO)], around);
    let plan =
        plan_frame(&frame, &RenderSettings::from_assignments(&["bloom=off"]).unwrap(), HEADLESS).unwrap();
    let shadow_passes: Vec<_> = plan.graph.passes.iter().filter(|p| p.kind.is(&SHADOW)).collect();
    assert_eq!(shadow_passes.len(), 6);
    let view = &plan.shadow_views[0];
    assert_eq!(view.faces.len(), 6);
    let atlas = RenderSettings::default().shadow_atlas_size;
    assert_eq!(view.extent, (atlas, atlas), "the faces are regions of the atlas");
    // Each face's lists hold exactly the caster on its axis.
    for (list, pass) in plan.lists.iter().zip(&plan.graph.passes).take(6) {
        assert_eq!(list.draws, 1, "{}", pass.name);
    }
    // A point on each axis projects inside its own face's frustum; the faces are squares of
    // one size (at most half the default 2048 texels), inside the atlas and apart.
    let size = view.faces[0].viewport[2];
    assert!(size.is_power_of_two() && size <= 1024, "{size}");
    for (f, face) in view.faces.iter().enumerate() {
        let (forward, _) = cube_face_axes(f);
        let clip = face.clip_from_world * (forward * 2.0).extend(1.0);
        let ndc = clip.truncate() / clip.w;
        assert!(ndc.x.abs() < 1e-4 && ndc.y.abs() < 1e-4 && (0.0..1.0).contains(&ndc.z), "face {f}");
        let [x, y, w, h] = face.viewport;
        assert!((w, h) == (size, size) && x + w <= atlas && y + h <= atlas, "face {f}: {:?}", face.viewport);
        for other in &view.faces[f + 1..] {
            let [ox, oy, ..] = other.viewport;
            assert!(x + w <= ox || ox + size <= x || y + h <= oy || oy + size <= y, "faces overlap");
        }
    }
}

#[test]
fn transparent_draws_get_their_own_pass_after_the_sky_back_to_front() {
    let mut near = draw(Vec3::new(0.0, 0.0, 4.0), true);
    near.transparent = true;
    let mut far = draw(Vec3::new(0.0, 0.0, -4.0), true);
    far.transparent = true;
    let frame = scene(vec![sun(false)], vec![draw(Vec3::ZERO, true), near, far]);
    let settings = RenderSettings::from_assignments(&["bloom=off", "sky=on"]).unwrap();
    let plan = plan_frame(&frame, &settings, HEADLESS).unwrap();
    assert_eq!(plan.graph.pass_names(), ["forward", "sky", "transparent", "tonemap", "readback"]);
    assert_eq!(plan.lists[0].draws, 1, "the forward pass draws only the opaque object");
    assert_eq!(plan.lists[2].instances, [2, 1], "the farther draw first");
    // Deferred: the G-buffer leaves them out too; an opaque scene has no transparent pass.
    let deferred = RenderSettings { path: RenderPath::Deferred, ..settings.clone() };
    let plan = plan_frame(&frame, &deferred, HEADLESS).unwrap();
    assert_eq!(plan.lists[0].draws, 1);
    assert!(plan.graph.pass_names().contains(&"transparent"));
    let opaque = scene(vec![sun(false)], vec![draw(Vec3::ZERO, true)]);
    assert!(!passes(&opaque, &["bloom=off"], HEADLESS).contains(&"transparent".to_string()));
}

#[test]
fn the_shadow_filter_mask_names_the_filters_the_frame_uses() {
    let frame = scene(vec![sun(true), spot_at(Vec3::Y * 4.0, Vec3::NEG_Y)], vec![draw(Vec3::ZERO, true)]);
    let plan = plan_frame(&frame, &RenderSettings::default(), HEADLESS).unwrap();
    assert_eq!(plan.shadow_filters(), 1 << 2, "both maps use the default PCF 3x3");
    let mut mixed = frame.clone();
    mixed.lights[1].shadow.filter = ShadowFilter::Pcss;
    let plan = plan_frame(&mixed, &RenderSettings::default(), HEADLESS).unwrap();
    assert_eq!(plan.shadow_filters(), 1 << 2 | 1 << 5);
    let plan = plan_frame(&frame, &RenderSettings::from_assignments(&["shadows=off"]).unwrap(), HEADLESS);
    assert_eq!(plan.unwrap().shadow_filters(), 0, "no maps, no shadow code");
}

#[test]
fn a_scene_with_a_skybox_calls_for_the_sky_pass() {
    let mut frame = scene(vec![sun(false)], vec![draw(Vec3::ZERO, true)]);
    frame.skybox = true;
    assert_eq!(passes(&frame, &["bloom=off"], HEADLESS), ["forward", "sky", "tonemap", "readback"]);
    assert_eq!(passes(&frame, &["bloom=off", "sky=off"], HEADLESS), ["forward", "tonemap", "readback"]);
}

#[test]
fn forced_passes_keep_what_culling_drops() {
    let away = scene(vec![spot_at(Vec3::Y * 4.0, Vec3::Y)], vec![draw(Vec3::ZERO, true)]);
    assert_eq!(passes(&away, &["bloom_intensity=0"], HEADLESS), ["forward", "tonemap", "readback"]);
    let forced = passes(&away, &["bloom_intensity=0", "bloom_levels=1", "force_passes=on"], HEADLESS);
    assert_eq!(forced, ["shadow 0", "forward", "sky", "bloom bright", "tonemap", "readback"]);
}

/// Where the world origin lands in shadow-map texels.
fn origin_texel(view: &ShadowView) -> Vec2 {
    let clip = view.clip_from_world() * Vec4::W;
    (clip.truncate().truncate() / clip.w) * 0.5 * view.extent.0 as f32
}

#[test]
fn directional_map_moves_in_whole_texels_and_keeps_its_size_as_the_camera_moves() {
    let sun = FrameLight { casts_shadows: true, ..sun(true) };
    // A large scene the camera sees only part of: the map follows the camera.
    let bounds = Aabb::new(Vec3::new(-200.0, 0.0, -200.0), Vec3::new(200.0, 5.0, 200.0));
    let settings = RenderSettings::default();
    let mut camera = scene(vec![], vec![]).camera;
    camera.near = 0.5;
    let first = shadow_view_alone(0, &sun, &bounds, &camera, 1.5, &settings).unwrap();
    assert!(first.params.x < 400.0 / 2048.0, "fitted to the view, not the whole scene");
    let mut moved = 0;
    for step in 1..40 {
        let offset = Vec3::new(0.013 * step as f32, 0.0, -0.007 * step as f32);
        let mut c = camera;
        c.eye += offset;
        c.target += offset + Vec3::new(0.0, 0.0, 0.01 * step as f32);
        let view = shadow_view_alone(0, &sun, &bounds, &c, 1.5, &settings).unwrap();
        assert_eq!(view.params.x, first.params.x, "texel size unchanged by small moves");
        let shift = origin_texel(&view) - origin_texel(&first);
        assert!((shift - shift.round()).abs().max_element() < 2e-2, "shift {shift} is not whole texels");
        moved += (shift.abs().max_element() > 0.5) as i32;
    }
    assert!(moved > 0, "the map followed the camera");
}

#[test]
fn finite_checks_are_compute_passes_after_each_colour_images_last_writer_and_only_when_asked() {
    let frame = scene(vec![sun(false)], vec![draw(Vec3::ZERO, true)]);
    let mut settings = RenderSettings::from_assignments(&["bloom=off", "path=deferred"]).unwrap();
    let plain = plan_frame(&frame, &settings, HEADLESS).unwrap();
    assert!(plain.finite_checks.is_none());
    assert!(plain.graph.passes.iter().all(|p| p.pass_type == PassType::Graphics || p.kind.is(&READBACK)));
    settings.check_finite = true;
    let plan = plan_frame(&frame, &settings, HEADLESS).unwrap();
    assert_eq!(
        plan.graph.pass_names(),
        [
            "clear finite counts",
            "gbuffer",
            "finite check 0",
            "finite check 1",
            "lighting",
            "finite check 2",
            "tonemap",
            "readback",
            "finite readback"
        ]
    );
    let (counts, images) = plan.finite_checks.clone().unwrap();
    assert_eq!(images.len(), 3, "albedo, normal and the lit image");
    let check = plan.graph.passes.iter().find(|p| p.name == "finite check 2").unwrap();
    assert_eq!(check.pass_type, PassType::Compute);
    assert_eq!(check.reads, [(images[2], Access::Sampled)]);
    // The counters go from the transfer clear through each compute check to the host, each
    // step a buffer barrier that waits for the one before.
    let on_counts = |name: &str| {
        let pass = plan.graph.passes.iter().find(|p| p.name == name).unwrap();
        pass.barriers.iter().find(|b| b.resource == counts).cloned().unwrap()
    };
    let first = on_counts("finite check 0");
    assert_eq!(first.after, [PriorUse { access: Access::TransferDst, pass_type: PassType::Transfer }]);
    let host = on_counts("finite readback");
    assert_eq!(host.to, Access::HostRead);
    assert_eq!(host.after, [PriorUse { access: Access::StorageWrite, pass_type: PassType::Compute }]);
}

#[test]
fn bloom_levels_stop_at_the_half_size_images_full_mip_chain() {
    let frame = scene(vec![sun(false)], vec![draw(Vec3::ZERO, true)]);
    // 16x16: the chain is 8x8, 4x4, 2x2, 1x1; a fifth and sixth level would be 1x1 again.
    let tiny = OutputDesc { width: 16, height: 16, ..HEADLESS };
    let names = passes(&frame, &["bloom_levels=6", "bloom_intensity=0.5"], tiny);
    let bloom: Vec<&str> = names.iter().map(String::as_str).filter(|n| n.starts_with("bloom")).collect();
    assert_eq!(
        bloom,
        [
            "bloom bright",
            "bloom down 1",
            "bloom down 2",
            "bloom down 3",
            "bloom up 2",
            "bloom up 1",
            "bloom up 0"
        ]
    );
    let full = passes(&frame, &["bloom_levels=6", "bloom_intensity=0.5"], HEADLESS);
    assert_eq!(
        full.iter().filter(|n| n.starts_with("bloom down")).count(),
        5,
        "256x256 has room for 6 levels"
    );
}

/// Every frame shape: both paths, every effect on and off, passes forced or not, and each
/// output (readback, present, the editor's UI with uploads and a screenshot, readback with
/// texture uploads).
fn every_frame_shape() -> Vec<FramePlan> {
    let mut translucent = draw(Vec3::new(0.0, 0.0, 2.0), false);
    translucent.transparent = true;
    let lights = vec![sun(true), spot_at(Vec3::new(0.0, 4.0, 0.0), Vec3::NEG_Y), point_at(Vec3::Y * 3.0)];
    let frame = FrameScene { skybox: true, ..scene(lights, vec![draw(Vec3::ZERO, true), translucent]) };
    let present = OutputDesc { kind: OutputKind::Present, ..HEADLESS };
    let effects = ["bloom_levels=3", "blur=2", "grayscale=on", "grid=on", "sky=on"];
    let mut plans = Vec::new();
    for path in ["path=forward", "path=deferred"] {
        for (on, forced) in [(&[][..], "force_passes=off"), (&effects[..], "force_passes=on")] {
            let mut all: Vec<&str> = vec![path, forced];
            all.extend_from_slice(on);
            let mut settings = RenderSettings::from_assignments(&all).unwrap();
            settings.check_finite = !on.is_empty();
            for output in [
                HEADLESS,
                present,
                editor(2, true),
                OutputDesc { uploads: Uploads { meshes: 1, textures: 2 }, ..HEADLESS },
            ] {
                plans.push(plan_frame(&frame, &settings, output).unwrap());
            }
        }
    }
    plans
}

#[test]
fn every_planned_pass_is_run_by_an_entry_and_every_entry_is_planned() {
    let plans = every_frame_shape();
    for plan in &plans {
        assert_eq!(check_kinds(plan), Ok(()), "{:?}", plan.graph.pass_names());
    }
    for pass in PASSES {
        for def in pass.kinds() {
            let planned = plans.iter().flat_map(|p| &p.graph.passes).any(|p| p.kind.is(def));
            assert!(planned, "no frame shape plans a pass of kind {}", def.name);
        }
    }
}

#[test]
fn a_pass_of_a_kind_no_entry_runs_is_refused_by_name() {
    static FOREIGN: PassDef = PassDef::graphics("Forward");
    let frame = scene(vec![sun(false)], vec![draw(Vec3::ZERO, false)]);
    let mut plan = plan_frame(&frame, &RenderSettings::default(), HEADLESS).unwrap();
    assert_eq!(check_kinds(&plan), Ok(()));
    let forward = plan.graph.passes.iter_mut().find(|p| p.kind.is(&FORWARD)).unwrap();
    forward.kind = PassKind::new(&FOREIGN);
    let err = check_kinds(&plan).unwrap_err();
    assert!(err.contains("\"forward\"") && err.contains("Forward"), "{err}");
}

#[test]
fn copies_of_one_mesh_are_one_draw_call_in_the_camera_and_shadow_lists() {
    let copies =
        (0..2000).map(|i| draw(Vec3::new((i % 50) as f32 * 0.05 - 1.25, 0.0, (i / 50) as f32 * -0.05), true));
    let frame = scene(vec![sun(true)], copies.collect());
    for (path, list) in [("forward", "forward"), ("deferred", "gbuffer")] {
        let settings = RenderSettings::from_assignments(&["bloom=off", &format!("path={path}")]).unwrap();
        let plan = plan_frame(&frame, &settings, HEADLESS).unwrap();
        for name in ["shadow 0", list] {
            let list = &plan.lists[plan.graph.pass_names().iter().position(|p| *p == name).unwrap()];
            assert_eq!((list.draws, list.draw_calls), (2000, 1), "{name}");
        }
        let off = RenderSettings { instancing: false, ..settings };
        let plan = plan_frame(&frame, &off, HEADLESS).unwrap();
        assert!(plan.lists.iter().filter(|l| l.draws == 2000).all(|l| l.draw_calls == 2000));
    }
}

#[test]
fn the_lit_shaders_loop_over_lights_only_as_the_frame_needs() {
    use crate::passes::forward::{light_loop_bits, lit_variant};
    let point = |at: Vec3| FrameLight {
        kind: LightKind::Point,
        position: at,
        range: 1.0,
        casts_shadows: false,
        ..sun(false)
    };
    let bits = |lights: Vec<FrameLight>| {
        let frame = scene(lights, vec![draw(Vec3::ZERO, true)]);
        let plan = plan_frame(&frame, &RenderSettings::default(), HEADLESS).unwrap();
        assert_eq!(
            lit_variant(&plan) & light_loop_bits(&LightLoop::None),
            light_loop_bits(&plan.lights.shading)
        );
        plan.lights.shading
    };
    // Nothing in view: no light loop at all (the variant's COAL_LIGHT_LOOP 0).
    assert_eq!(bits(vec![point(Vec3::new(0.0, 0.0, 40.0))]), LightLoop::None);
    assert_eq!(light_loop_bits(&LightLoop::None), 3 << 18);
    // One light: the loop over every light, and no culling pass.
    assert_eq!(bits(vec![point(Vec3::ZERO)]), LightLoop::All);
    assert_eq!(light_loop_bits(&LightLoop::All), 0);
    // Enough small ones: clustered.
    let many = (0..coal_engine::plan::MIN_CULLED_LIGHTS).map(|i| point(Vec3::X * i as f32 * 0.5)).collect();
    assert!(matches!(bits(many), LightLoop::Clustered(_)));
}
