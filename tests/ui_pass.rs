//! The UI pass on a real device, without a window system: a UI frame drawn over the viewport
//! onto a "window" image, read back through the graph's screenshot copy. A texture upload, a
//! patch of it in a later frame, and its free all show in the pixels.

mod common;

use coal_engine::ui::{UiFilter, UiFrame, UiMesh, UiTexture, UiTextureUpdate, UiVertex};
use coal_vk::renderer::{FrameTarget, Renderer};
use coal_vk::sync::ImageAccess;
use coal_vk::targets::HeadlessTarget;
use coal_vk::{vk, Validation};

const SIZE: u32 = 16;

/// Two quads in points: the left half samples managed texture 1, the right half the viewport.
fn quads(ui: &mut UiFrame) {
    let half = SIZE as f32 / 2.0;
    for (x0, texture) in [(0.0, UiTexture::Managed(1)), (half, UiTexture::Viewport)] {
        let base = ui.vertices.len() as u32;
        for (x, y) in [(x0, 0.0), (x0 + half, 0.0), (x0 + half, SIZE as f32), (x0, SIZE as f32)] {
            let uv = [(x - x0) / half, y / SIZE as f32];
            ui.vertices.push(UiVertex { pos: [x, y], uv, color: [255; 4] });
        }
        let first = ui.indices.len() as u32;
        ui.indices.extend([0, 1, 2, 0, 2, 3]);
        let clip = [0.0, 0.0, SIZE as f32, SIZE as f32];
        ui.meshes.push(UiMesh { clip, texture, indices: first..first + 6, base_vertex: base });
    }
}

fn texel(id: u64, pos: Option<[u32; 2]>, rgba: [u8; 4]) -> UiTextureUpdate {
    UiTextureUpdate { id, pos, size: [1, 1], rgba: rgba.to_vec(), filter: UiFilter::Nearest }
}

/// Draws `ui` over this frame's viewport; returns the window's RGBA texels.
fn frame(
    renderer: &mut Renderer,
    viewport: &mut HeadlessTarget,
    window: &HeadlessTarget,
    ui: UiFrame,
) -> Vec<u8> {
    renderer.set_ui(ui);
    renderer.request_screenshot();
    renderer.begin_frame().expect("frame slot");
    let target = FrameTarget {
        color: viewport.target(),
        before: viewport.access,
        after: ImageAccess::SampledFragment,
        wait: None,
        signal: None,
        window: Some(window.target()),
    };
    let scene = common::graphs::empty_scene();
    let plan = renderer.plan(&scene, &target).expect("plan");
    let names = plan.graph.pass_names();
    assert!(names.ends_with(&["ui", "screenshot", "screenshot readback", "present"]), "{names:?}");
    renderer.execute(&scene, &plan, &target).expect("execute");
    viewport.access = ImageAccess::SampledFragment;
    renderer.take_screenshot().expect("screenshot").expect("a copy of the window").to_rgba8()
}

fn at(texels: &[u8], x: u32, y: u32) -> [u8; 4] {
    let i = 4 * (y * SIZE + x) as usize;
    [texels[i], texels[i + 1], texels[i + 2], texels[i + 3]]
}

#[test]
fn uploads_patches_and_frees_of_ui_textures_show_in_the_window() {
    // Surface extensions make the device enable VK_KHR_swapchain, whose present layout the
    // graph leaves the window in; no window system is needed.
    let device = coal_vk::create_device(
        &coal_vk::InstanceDesc {
            validation: Validation::Required,
            surface_extensions: vec![vk::KHR_SURFACE_NAME],
        },
        &coal_vk::DeviceDesc::default(),
    )
    .expect("device");
    let log = device.instance.messages();
    {
        let cache = coal_vk::pipelines::PipelineCache::new(&device, None).expect("pipeline cache");
        let shaders = coal_vk::ShaderLibrary::builtin().with_cache_dir(None);
        let mut renderer = Renderer::new(&device, shaders, cache).expect("renderer");
        let mut viewport = HeadlessTarget::srgb(&device, SIZE / 2, SIZE).expect("viewport");
        let window = HeadlessTarget::new(&device, SIZE, SIZE, vk::Format::B8G8R8A8_SRGB).expect("window");

        let mut ui = UiFrame { pixels_per_point: 1.0, ..UiFrame::default() };
        quads(&mut ui);
        ui.updates.push(texel(1, None, [255, 0, 0, 255]));
        let first = frame(&mut renderer, &mut viewport, &window, ui.clone());
        assert_eq!(at(&first, 2, 8), [255, 0, 0, 255], "the uploaded texture, exactly");
        let scene_texel = at(&first, 12, 8);
        assert_ne!(scene_texel, [255, 0, 0, 255], "the right half shows the viewport");

        // A patch over the texture's one texel, in a later frame (the first may be in flight).
        let mut patched = ui.clone();
        patched.updates = vec![texel(1, Some([0, 0]), [0, 255, 0, 255])];
        let second = frame(&mut renderer, &mut viewport, &window, patched);
        assert_eq!(at(&second, 2, 8), [0, 255, 0, 255], "the patched texture");
        assert_eq!(at(&second, 12, 8), scene_texel, "the viewport is unchanged");

        // Freed: its mesh is no longer drawn, the window's clear colour shows there.
        let mut freed = ui.clone();
        freed.updates.clear();
        freed.frees = vec![1];
        let third = frame(&mut renderer, &mut viewport, &window, freed);
        assert_eq!(at(&third, 2, 8), [0, 255, 0, 255], "freed after the frame that drew it");
        let mut after = ui;
        after.updates.clear();
        let fourth = frame(&mut renderer, &mut viewport, &window, after);
        let cleared = at(&fourth, 2, 8);
        assert!(cleared[..3].iter().all(|&c| c < 60), "the background where the texture was: {cleared:?}");
        renderer.finish().expect("finish");
    }
    device.wait_idle().expect("idle");
    drop(device);
    common::assert_clean(&log);
}
