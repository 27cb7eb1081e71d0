//! Deep hierarchies are user data: a 100,000-deep parent chain goes through loading,
//! propagation, extraction, picking, re-parenting and saving on a 2 MiB stack (a test thread's
//! default), with the same results a shallow scene gives.

use crate::picking::{pick, BvhCache, Ray};
use crate::scene::hierarchy::SceneError;
use crate::scene::{Name, Parent, Scene, WorldTransform};
use crate::scene_file::{load_scene_str, scene_to_doc, scene_to_string};
use glam::Vec3;
use hecs::Entity;
use std::path::Path;

const DEPTH: usize = 100_000;

/// Runs `f` on a thread with a 2 MiB stack, so recursion per level would overflow whatever
/// `RUST_MIN_STACK` says.
fn on_small_stack<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    let thread = std::thread::Builder::new().stack_size(2 << 20).spawn(f).expect("spawn a test thread");
    thread.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic))
}

/// A scene file of a `depth`-deep chain of unit cubes, each one unit along +X from its parent
/// (the root one unit from the origin), so the entity at depth `d` sits at x = d + 1. Only the
/// root and the deepest entity are named.
fn chain_text(depth: usize) -> String {
    let mut text = String::from("(version: 1, entities: [\n");
    for i in 0..depth {
        let parent = if i == 0 { String::new() } else { format!("parent: Some({}), ", i - 1) };
        let name = match i {
            0 => "name: Some(\"Root\"), ",
            _ if i == depth - 1 => "name: Some(\"Deepest\"), ",
            _ => "",
        };
        text.push_str(&format!(
            "(id: {i}, {name}{parent}transform: (translation: (1.0, 0.0, 0.0)), render: Some((model: Cube))),\n"
        ));
    }
    text.push_str("])");
    text
}

fn load_chain(depth: usize) -> Scene {
    let (scene, warnings) =
        load_scene_str(&chain_text(depth), Path::new("chain.scene.ron"), Path::new("."), &|_| {})
            .expect("the chain loads");
    assert!(warnings.is_empty(), "{warnings:?}");
    scene
}

fn named(scene: &Scene, name: &str) -> Entity {
    let found = scene.world.query::<&Name>().iter().find(|(_, n)| n.0 == name).map(|(e, _)| e);
    found.unwrap_or_else(|| panic!("no entity named {name}"))
}

#[test]
fn hundred_thousand_deep_chain_loads_propagates_and_extracts_without_stack_overflow() {
    on_small_stack(|| {
        let mut scene = load_chain(DEPTH);
        let report = scene.update(0.0).propagation;
        assert_eq!((report.updated, report.levels, report.cycles_broken), (DEPTH, DEPTH, 0));
        let deepest = named(&scene, "Deepest");
        // Sums of 1.0 are exact in f32 up to 2^24, so the products are exact too.
        let expected = Vec3::new(DEPTH as f32, 0.0, 0.0);
        let world = scene.world.get::<&WorldTransform>(deepest).expect("a world transform").0;
        assert_eq!(world.w_axis.truncate(), expected);
        assert_eq!(scene.world_matrix(deepest).expect("exists").w_axis.truncate(), expected);

        let frame = scene.extract(1.0);
        assert_eq!(frame.draws.len(), DEPTH);
        let draw = frame.draws.iter().find(|d| d.entity == Some(deepest)).expect("the deepest is drawn");
        assert_eq!(draw.world.w_axis.truncate(), expected);
    });
}

#[test]
fn a_ray_at_the_deepest_entity_of_a_hundred_thousand_deep_chain_picks_it() {
    on_small_stack(|| {
        let mut scene = load_chain(DEPTH);
        scene.update(0.0);
        let deepest = named(&scene, "Deepest");
        let frame = scene.extract(1.0);
        let ray = Ray::new(Vec3::new(DEPTH as f32, 0.0, 10.0), Vec3::NEG_Z).expect("a ray");
        let hit = pick(&frame, &scene.assets, &mut BvhCache::new(), &ray).expect("a hit");
        assert_eq!(hit.entity, Some(deepest));
        // The cube's front face, half a unit in front of its centre.
        assert!((hit.t - 9.5).abs() < 1e-3, "t = {}", hit.t);
    });
}

#[test]
fn reparenting_in_a_hundred_thousand_deep_chain_refuses_a_cycle_and_keeps_the_world_transform() {
    on_small_stack(|| {
        let mut scene = load_chain(DEPTH);
        let (root, deepest) = (named(&scene, "Root"), named(&scene, "Deepest"));
        assert_eq!(
            scene.set_parent(root, Some(deepest), true),
            Err(SceneError::Cycle { child: root, parent: deepest })
        );
        scene.set_parent(deepest, None, true).expect("the deepest becomes a root");
        assert!(scene.world.get::<&Parent>(deepest).is_err());
        scene.update(0.0);
        let world = scene.world.get::<&WorldTransform>(deepest).expect("a world transform").0;
        assert_eq!(world.w_axis.truncate(), Vec3::new(DEPTH as f32, 0.0, 0.0));
    });
}

#[test]
fn hundred_thousand_deep_chain_saves_and_reloads_to_the_same_document() {
    on_small_stack(|| {
        let scene = load_chain(DEPTH);
        let dir = Path::new(".");
        let doc = scene_to_doc(&scene, dir).expect("a document");
        assert_eq!(doc.entities.len(), DEPTH);
        assert_eq!(doc.entities.iter().filter(|e| e.parent.is_none()).count(), 1);
        let text = scene_to_string(&scene, dir).expect("RON text");
        let (again, _) =
            load_scene_str(&text, Path::new("again.scene.ron"), dir, &|_| {}).expect("it loads again");
        assert_eq!(scene_to_doc(&again, dir).expect("a document"), doc);
    });
}
