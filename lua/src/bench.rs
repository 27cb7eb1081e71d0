//! `coal bench lua`: the cost of scripted entities, per entity update and in allocations.
//!
//! Allocations are counted by [`CountingAllocator`] when the running binary installs it as
//! its global allocator (`lua/examples/bench_lua.rs` does); otherwise the report says so and
//! gives only the Lua heap size.

use crate::{Input, Script, ScriptHost, ScriptLimits};
use coal_engine::scene::{Scene, Transform, WorldTransform};
use glam::Vec3;
use std::alloc::{GlobalAlloc, Layout, System};
use std::fmt::Write;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);
static INSTALLED: AtomicBool = AtomicBool::new(false);

/// The system allocator, counting allocations (and reallocations) for [`allocations`]. Install
/// it in a binary with `#[global_allocator] static A: CountingAllocator = CountingAllocator;`.
pub struct CountingAllocator;

// SAFETY: every method forwards to `System` with the caller's arguments unchanged, so it
// upholds `GlobalAlloc`'s contract exactly as `System` does; the counters are plain atomics.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        INSTALLED.store(true, Ordering::Relaxed);
        // SAFETY: forwarded from the caller, who upholds `alloc`'s contract.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        INSTALLED.store(true, Ordering::Relaxed);
        // SAFETY: as in `alloc`.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from this allocator, which is `System` underneath.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: as in `dealloc`, with the caller's `realloc` contract.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Allocations (and reallocations) so far, or `None` when [`CountingAllocator`] is not the
/// global allocator of this binary.
pub fn allocations() -> Option<u64> {
    INSTALLED.load(Ordering::Relaxed).then(|| ALLOCATIONS.load(Ordering::Relaxed))
}

/// Every entity reads its position and writes it back moved: the smallest useful update, so
/// the figure is the per-entity cost of the scripting layer itself.
const SCRIPT: &str = r#"
local speed = 0.5 + (entity.id % 7) * 0.1
function update(dt)
  local x, y, z = entity:position()
  entity:set_position(x + speed * dt, y, z)
end
"#;

/// Runs `entities` entities with a script that moves them, for `frames` frames after one
/// warm-up frame (which starts the scripts), and reports the time per entity update and the
/// allocations per frame.
pub fn bench_lua(entities: usize, frames: usize) -> String {
    let frames = frames.max(1);
    let dir = std::env::temp_dir().join(format!("coal-bench-lua-{}", std::process::id()));
    let path = dir.join("move.lua");
    if let Err(e) = std::fs::create_dir_all(&dir).and_then(|()| std::fs::write(&path, SCRIPT)) {
        return format!("bench lua: cannot write {}: {e}\n", path.display());
    }
    let mut scene = Scene::default();
    let script = Script::new(&path);
    for i in 0..entities {
        let t = Transform::from_translation(Vec3::new(0.0, i as f32 * 0.01, 0.0));
        scene.world.spawn((t, WorldTransform::default(), script.clone()));
    }
    let mut host = ScriptHost::new(ScriptLimits::default());
    let input = Input::default();
    let dt = 1.0 / 60.0;

    let start = Instant::now();
    let warmup = host.update(&mut scene, dt, &input);
    let startup = start.elapsed();
    let mut out = String::new();
    if let Some(e) = warmup.errors.first() {
        let _ = writeln!(out, "bench lua: the script failed: {e}");
        let _ = std::fs::remove_dir_all(&dir);
        return out;
    }
    let lua_before = host.used_memory();

    let (mut scripts, mut engine) = (Vec::with_capacity(frames), Vec::with_capacity(frames));
    let (mut script_allocs, mut engine_allocs) = (0u64, 0u64);
    let mut errors = 0;
    for _ in 0..frames {
        let a0 = allocations();
        let t0 = Instant::now();
        errors += host.run_scripts(&mut scene, dt, &input).len();
        let t1 = Instant::now();
        let a1 = allocations();
        scene.update_with(dt, host.commands(), |_, _| {});
        let t2 = Instant::now();
        let a2 = allocations();
        scripts.push(t1 - t0);
        engine.push(t2 - t1);
        if let (Some(a0), Some(a1), Some(a2)) = (a0, a1, a2) {
            script_allocs += a1 - a0;
            engine_allocs += a2 - a1;
        }
    }
    let lua_after = host.used_memory();
    let _ = std::fs::remove_dir_all(&dir);

    // Per frame: median (min-max) in ms; per entity: the median frame's time over the entities.
    let whole: Vec<Duration> = scripts.iter().zip(&engine).map(|(a, b)| *a + *b).collect();
    let per_frame = |d: &[Duration]| coal_engine::bench_stats::Spread::of_ms(d);
    let per_entity = |d: &[Duration]| per_frame(d).median * 1e3 / entities.max(1) as f64;
    let profile =
        if cfg!(debug_assertions) { "debug build: measure with --release" } else { "release build" };
    let _ = writeln!(
        out,
        "lua: {entities} scripted entities, {frames} frames ({profile}); ms/frame: median (min-max) over the frames"
    );
    let _ = writeln!(
        out,
        "  first frame (top level + start of every entity): {:.2} ms",
        startup.as_secs_f64() * 1e3
    );
    let _ = writeln!(
        out,
        "  scripts (Lua update, staging, queueing):  {:>24} ms/frame  {:.3} us per entity update",
        per_frame(&scripts).to_string(),
        per_entity(&scripts)
    );
    let _ = writeln!(
        out,
        "  engine (apply queued edits, propagate):  {:>24} ms/frame  {:.3} us per entity",
        per_frame(&engine).to_string(),
        per_entity(&engine)
    );
    let _ = writeln!(
        out,
        "  whole update:                            {:>24} ms/frame  {:.3} us per entity",
        per_frame(&whole).to_string(),
        per_entity(&whole)
    );
    match allocations() {
        Some(_) => {
            let _ = writeln!(
                out,
                "  allocations per frame (counting allocator): scripts {:.1}, engine {:.1}",
                script_allocs as f64 / frames as f64,
                engine_allocs as f64 / frames as f64
            );
        }
        None => {
            let _ =
                writeln!(out, "  allocations per frame: not counted (no CountingAllocator in this binary)");
        }
    }
    let _ = writeln!(
        out,
        "  Lua heap: {:.1} KiB after warm-up, {:.1} KiB after the frames ({:+} bytes)",
        lua_before as f64 / 1024.0,
        lua_after as f64 / 1024.0,
        lua_after as i64 - lua_before as i64
    );
    if errors > 0 {
        let _ = writeln!(out, "  {errors} script errors during the frames");
    }
    out
}
