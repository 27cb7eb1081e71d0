//! Scene meshes and textures reach the device through the frames' upload passes, under
//! validation: with a byte budget they arrive over several frames (meshes first; placeholders
//! until then, with two frames in flight), the last frame looks exactly like an upload of
//! everything at once, and a scene uploaded again keeps what the device already holds.

mod common;

use coal::headless::load_scene;
use coal::scenes::LoadedScene;
use coal_engine::plan::Uploads;
use coal_vk::pipelines::PipelineCache;
use coal_vk::renderer::{FrameStats, Renderer};
use coal_vk::targets::HeadlessTarget;
use std::path::PathBuf;
use std::sync::Arc;

const SIZE: u32 = 64;

fn pbr_scene() -> LoadedScene {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/gltf/pbr.gltf");
    load_scene(Some(&path), None).expect("pbr.gltf loads")
}

/// A validated device, a renderer with two recording workers and a headless target.
struct Rig {
    renderer: Option<Renderer>,
    target: Option<HeadlessTarget>,
    device: Arc<coal_vk::Device>,
    log: Arc<coal_vk::MessageLog>,
}

impl Rig {
    fn new(budget: Option<u64>) -> Rig {
        let (device, log, shaders) = common::validated_compute_device();
        let cache = PipelineCache::new(&device, None).expect("pipeline cache");
        let mut renderer = Renderer::with_workers(&device, shaders, cache, 2).expect("renderer");
        renderer.upload_budget = budget;
        let target = HeadlessTarget::srgb(&device, SIZE, SIZE).expect("target");
        Rig { renderer: Some(renderer), target: Some(target), device, log }
    }

    fn renderer(&mut self) -> &mut Renderer {
        self.renderer.as_mut().expect("live")
    }

    /// Renders one frame of `scene` (nothing waits for it) and returns what it did.
    fn frame(&mut self, scene: &LoadedScene) -> FrameStats {
        let target = self.target.as_mut().expect("live");
        let renderer = self.renderer.as_mut().expect("live");
        renderer.begin_frame().expect("frame slot");
        renderer.render(&scene.frame(1.0), &target.frame_target()).expect("frame");
        target.rendered();
        renderer.stats().clone()
    }

    /// The last frame's pixels, once it has finished.
    fn image(&mut self) -> Vec<u8> {
        self.target.as_mut().expect("live").read(&self.device).expect("readback").to_rgba8()
    }

    /// Destroys everything and asserts the layer reported nothing, leaks included.
    fn finish(mut self) {
        self.renderer = None;
        self.target = None;
        let log = self.log.clone();
        drop(self);
        common::assert_clean(&log);
    }
}

fn largest_difference(a: &[u8], b: &[u8]) -> u8 {
    a.iter().zip(b).map(|(x, y)| x.abs_diff(*y)).max().unwrap_or(0)
}

/// What `scene`'s assets hold to upload.
fn everything(scene: &LoadedScene) -> Uploads {
    let assets = &scene.scene.assets;
    Uploads { meshes: assets.meshes.len() as u32, textures: assets.textures.len() as u32 }
}

fn uploads(meshes: u32, textures: u32) -> Uploads {
    Uploads { meshes, textures }
}

/// The image of `scene` with everything uploaded in the first frame (no budget).
fn all_at_once(scene: &LoadedScene) -> Vec<u8> {
    let mut rig = Rig::new(None);
    rig.renderer().upload(&scene.scene.assets).expect("upload");
    let stats = rig.frame(scene);
    assert_eq!((stats.uploads, stats.pending), (everything(scene), Uploads::default()));
    assert_eq!(stats.passes[..2], ["scene uploads", "scene resident"]);
    let image = rig.image();
    rig.finish();
    image
}

#[test]
fn with_a_budget_the_scene_arrives_a_frame_at_a_time_and_ends_as_an_upload_of_all_at_once() {
    let scene = pbr_scene();
    let all = everything(&scene);
    assert!(all.meshes >= 1 && all.textures >= 3, "pbr.gltf has a mesh and a texture per slot: {all:?}");
    let reference = all_at_once(&scene);
    // One byte: every frame takes exactly one mesh or texture, meshes first.
    let mut rig = Rig::new(Some(1));
    rig.renderer().upload(&scene.scene.assets).expect("upload");
    assert_eq!(rig.renderer().pending_uploads(), all);
    let first = rig.frame(&scene);
    assert_eq!((first.uploads, first.pending), (uploads(1, 0), uploads(all.meshes - 1, all.textures)));
    let mut seen = vec![rig.image()];
    // The rest without waiting but for two images on the way: two frames in flight, each
    // slot's sets rewritten in turn.
    let steps = all.meshes + all.textures;
    for step in 1..steps {
        let stats = rig.frame(&scene);
        let done = step + 1;
        let meshes = all.meshes.saturating_sub(done);
        let textures = steps - done - meshes;
        assert_eq!(stats.pending, uploads(meshes, textures), "after {done} uploads");
        assert_eq!(stats.uploads.meshes + stats.uploads.textures, 1);
        assert_eq!(stats.passes[0], "scene uploads");
        if step == all.meshes {
            seen.push(rig.image());
        }
    }
    // The frame after the last upload is in the other slot: its sets must show the texture too.
    let after = rig.frame(&scene);
    assert_eq!(after.uploads, Uploads::default());
    assert!(!after.passes.iter().any(|p| p.starts_with("scene")), "{:?}", after.passes);
    let done = rig.image();
    assert_eq!(largest_difference(&done, &reference), 0, "streamed in, the frame is the same image");
    for (what, image) in ["the first mesh alone", "one texture of all"].iter().zip(&seen) {
        assert!(
            largest_difference(image, &reference) > 40,
            "with {what} resident the model must not look finished"
        );
    }
    rig.finish();
}

#[test]
fn an_upload_of_the_same_assets_keeps_the_textures_and_a_replaced_texture_alone_uploads_again() {
    let mut scene = pbr_scene();
    let reference = all_at_once(&scene);
    let mut rig = Rig::new(None);
    rig.renderer().upload(&scene.scene.assets).expect("upload");
    rig.frame(&scene);
    // An edit elsewhere (the editor uploads the assets again after every change).
    rig.renderer().upload(&scene.scene.assets).expect("upload again");
    assert_eq!(rig.renderer().pending_uploads(), Uploads::default(), "everything is on the device");
    let again = rig.frame(&scene);
    assert_eq!(again.uploads, Uploads::default());
    rig.frame(&scene);
    assert_eq!(largest_difference(&rig.image(), &reference), 0);
    // A new base colour texture (inverted): it alone waits, and shows once uploaded.
    let assets = &mut scene.scene.assets;
    let base = assets.materials[0].base_color_texture.expect("pbr.gltf has a base colour texture");
    let mut inverted = (*assets.textures[base]).clone();
    for texel in inverted.mips[0].chunks_exact_mut(4) {
        texel[..3].iter_mut().for_each(|c| *c = 255 - *c);
    }
    assets.textures[base] = Arc::new(inverted);
    rig.renderer().upload(&scene.scene.assets).expect("upload the edit");
    assert_eq!(rig.renderer().pending_uploads(), uploads(0, 1));
    let edited = rig.frame(&scene);
    assert_eq!((edited.uploads, edited.pending), (uploads(0, 1), Uploads::default()));
    assert!(largest_difference(&rig.image(), &reference) > 40, "the inverted base colour shows");
    rig.finish();
}

#[test]
fn a_texture_and_a_mesh_used_twice_upload_once_even_when_uploaded_again_midway() {
    let plain = pbr_scene();
    let reference = all_at_once(&plain);
    let unique = everything(&plain);
    // A paste shares one texture between materials, and models share meshes: the same Arc at
    // a second index. The material now samples the second one.
    let mut scene = pbr_scene();
    let assets = &mut scene.scene.assets;
    let base = assets.materials[0].base_color_texture.expect("pbr.gltf has a base colour texture");
    assets.textures.push(assets.textures[base].clone());
    assets.materials[0].base_color_texture = Some(assets.textures.len() - 1);
    assets.meshes.push(assets.meshes[0].clone());
    let mut rig = Rig::new(Some(1));
    rig.renderer().upload(&scene.scene.assets).expect("upload");
    assert_eq!(rig.renderer().pending_uploads(), unique, "each Arc waits once");
    rig.frame(&scene);
    // Uploaded again before everything is resident (an edit while a model streams in): what
    // is resident stays so, the rest still waits once. Two copies of one image in one upload
    // pass would be a write-after-write hazard for the validation layer.
    rig.renderer().upload(&scene.scene.assets).expect("upload again");
    let left = unique.meshes + unique.textures - 1;
    let total = rig.renderer().pending_uploads();
    assert_eq!(total.meshes + total.textures, left);
    rig.renderer().upload_budget = None;
    let rest = rig.frame(&scene);
    assert_eq!(rest.uploads.meshes + rest.uploads.textures, left);
    rig.frame(&scene);
    assert_eq!(largest_difference(&rig.image(), &reference), 0, "the second index shows the texture");
    rig.finish();
}

#[test]
fn an_upload_of_the_same_assets_makes_no_image_not_even_the_sky() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden/scenes/sky_cube.scene.ron");
    let scene = load_scene(None, Some(&path)).expect("the sky scene loads");
    assert!(scene.scene.assets.skybox.is_some());
    let mut rig = Rig::new(None);
    rig.renderer().upload(&scene.scene.assets).expect("upload");
    rig.frame(&scene);
    let images = rig.device.resource_counts().images;
    // The editor uploads after every edit: the same sky and textures keep their images (a new
    // one would count here until the old scene's are destroyed, frames later).
    rig.renderer().upload(&scene.scene.assets).expect("upload again");
    assert_eq!(rig.device.resource_counts().images, images);
    rig.frame(&scene);
    rig.finish();
}

#[test]
fn a_frame_that_fails_after_taking_its_uploads_gives_them_back() {
    let mut scene = pbr_scene();
    let mut rig = Rig::new(None);
    rig.renderer().upload(&scene.scene.assets).expect("upload");
    // A plan made now uploads everything; it goes stale when the next frame uploads it all.
    let stale = {
        let target = rig.target.as_ref().expect("live").frame_target();
        rig.renderer().plan(&scene.frame(1.0), &target).expect("plan")
    };
    rig.frame(&scene);
    // A new base colour texture: one waits, and the stale plan asks for them all.
    let assets = &mut scene.scene.assets;
    let base = assets.materials[0].base_color_texture.expect("pbr.gltf has a base colour texture");
    let mut inverted = (*assets.textures[base]).clone();
    inverted.mips[0].chunks_exact_mut(4).for_each(|t| t[..3].iter_mut().for_each(|c| *c = 255 - *c));
    assets.textures[base] = Arc::new(inverted);
    rig.renderer().upload(&scene.scene.assets).expect("upload the edit");
    let target = rig.target.as_ref().expect("live").frame_target();
    let renderer = rig.renderer.as_mut().expect("live");
    renderer.begin_frame().expect("frame slot");
    let failed = renderer.execute(&scene.frame(1.0), &stale, &target);
    assert!(failed.is_err(), "a plan uploading more than waits is refused");
    // Nothing of that frame ran: the texture waits again, and the next frame uploads it.
    assert_eq!(rig.renderer().pending_uploads(), uploads(0, 1));
    let next = rig.frame(&scene);
    assert_eq!(next.uploads, uploads(0, 1));
    rig.frame(&scene);
    let image = rig.image();
    let reference = all_at_once(&scene);
    assert_eq!(largest_difference(&image, &reference), 0, "the inverted texture shows");
    rig.finish();
}
