//! Host memory of recorded command buffers. Vulkan has no query for it, but a driver must
//! allocate a command pool's memory through the `VkAllocationCallbacks` the pool was created
//! with (lavapipe does, through Mesa's common command pool): counting bytes in those callbacks
//! measures it exactly. The process's resident-set growth is printed beside it as a check.

use super::{call, forward_list, grid_frame, CommandPool, ForwardRig};
use coal_runtime::CliError;
use coal_vk::vk;
use std::alloc::Layout;
use std::ffi::c_void;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Bytes a driver holds through one set of allocation callbacks.
#[derive(Default)]
struct HostAllocations {
    live: AtomicUsize,
    peak: AtomicUsize,
    allocations: AtomicUsize,
}

impl HostAllocations {
    fn added(&self, size: usize) {
        let live = self.live.fetch_add(size, Ordering::Relaxed) + size;
        self.peak.fetch_max(live, Ordering::Relaxed);
        self.allocations.fetch_add(1, Ordering::Relaxed);
    }
}

/// Each block starts `align` bytes before the pointer handed out; its last 16 of those bytes
/// hold the requested size and alignment, which `free` needs to rebuild the layout.
const HEADER: usize = 16;

fn layout(size: usize, align: usize) -> Option<Layout> {
    Layout::from_size_align(size.checked_add(align)?, align).ok()
}

unsafe extern "system" fn allocate(
    user: *mut c_void,
    size: usize,
    alignment: usize,
    _scope: vk::SystemAllocationScope,
) -> *mut c_void {
    let align = alignment.max(HEADER).next_power_of_two();
    let Some(layout) = layout(size, align) else { return std::ptr::null_mut() };
    // SAFETY: the layout has a non-zero size (at least `align`).
    let base = unsafe { std::alloc::alloc(layout) };
    if base.is_null() {
        return std::ptr::null_mut();
    }
    // SAFETY: `base + align` is inside the block; the header's two words sit in the `align`
    // (>= 16) bytes before it, at 8-byte-aligned addresses.
    unsafe {
        let ptr = base.add(align);
        ptr.cast::<usize>().sub(2).write(size);
        ptr.cast::<usize>().sub(1).write(align);
        // SAFETY: `user` is the HostAllocations these callbacks were created with; it
        // outlives the pool (see `measure`).
        (*user.cast::<HostAllocations>()).added(size);
        ptr.cast()
    }
}

unsafe extern "system" fn free(user: *mut c_void, memory: *mut c_void) {
    if memory.is_null() {
        return;
    }
    // SAFETY: `memory` came from `allocate`, which wrote the header in front of it.
    unsafe {
        let ptr = memory.cast::<u8>();
        let size = ptr.cast::<usize>().sub(2).read();
        let align = ptr.cast::<usize>().sub(1).read();
        (*user.cast::<HostAllocations>()).live.fetch_sub(size, Ordering::Relaxed);
        if let Some(layout) = layout(size, align) {
            std::alloc::dealloc(ptr.sub(align), layout);
        }
    }
}

unsafe extern "system" fn reallocate(
    user: *mut c_void,
    original: *mut c_void,
    size: usize,
    alignment: usize,
    scope: vk::SystemAllocationScope,
) -> *mut c_void {
    // SAFETY: the callbacks' contract: `original` is null or one of our blocks, and a
    // reallocation to size 0 is a free.
    unsafe {
        if original.is_null() {
            return allocate(user, size, alignment, scope);
        }
        if size == 0 {
            free(user, original);
            return std::ptr::null_mut();
        }
        let new = allocate(user, size, alignment, scope);
        if !new.is_null() {
            let old_size = original.cast::<usize>().sub(2).read();
            std::ptr::copy_nonoverlapping(original.cast::<u8>(), new.cast::<u8>(), old_size.min(size));
            free(user, original);
        }
        new
    }
}

/// The process's resident set, from /proc (Linux); `None` elsewhere.
fn resident_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    Some(line.split_whitespace().nth(1)?.parse::<u64>().ok()? * 1024)
}

/// Records a `draws`-draw frame (display-list path, one secondary) into a command pool created
/// with counting allocation callbacks, after a 1,000-draw warm-up in another pool, and
/// reports the bytes the pool holds and the resident-set growth.
pub(super) fn measure(rig: &ForwardRig, draws: usize) -> Result<String, CliError> {
    let device = &rig.device;
    {
        // Warm-up: the first recording pays one-time driver and code-page costs.
        let frame = grid_frame(1_000);
        let list = forward_list(&frame, false);
        rig.write_instances(&frame, &list)?;
        let mut pool = CommandPool::new(device)?;
        let cmd = pool.next(vk::CommandBufferLevel::SECONDARY)?;
        rig.record_list(cmd, &list, &list.chunks(1)[0])?;
    }
    let frame = grid_frame(draws);
    let list = forward_list(&frame, false);
    rig.write_instances(&frame, &list)?;
    let chunk = list.chunks(1).remove(0);

    let counts = Box::new(HostAllocations::default());
    let callbacks = vk::AllocationCallbacks::default()
        .user_data(std::ptr::from_ref::<HostAllocations>(&counts).cast_mut().cast())
        .pfn_allocation(Some(allocate))
        .pfn_reallocation(Some(reallocate))
        .pfn_free(Some(free));
    let info = vk::CommandPoolCreateInfo::default()
        .queue_family_index(device.queue_family)
        .flags(vk::CommandPoolCreateFlags::TRANSIENT);
    // SAFETY: `counts` outlives the pool (destroyed below with the same callbacks).
    let pool = unsafe { device.raw.create_command_pool(&info, Some(&callbacks)) }
        .map_err(call("vkCreateCommandPool"))?;
    let result = (|| {
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(pool)
            .level(vk::CommandBufferLevel::SECONDARY)
            .command_buffer_count(1);
        // SAFETY: the pool is used by this thread only.
        let cmd = unsafe { device.raw.allocate_command_buffers(&alloc) }
            .map_err(call("vkAllocateCommandBuffers"))?[0];
        let empty = counts.live.load(Ordering::Relaxed);
        let rss_before = resident_bytes();
        rig.record_list(cmd, &list, &chunk)?;
        let rss_after = resident_bytes();
        let held = counts.live.load(Ordering::Relaxed).saturating_sub(empty);
        Ok::<_, CliError>((held, rss_before, rss_after))
    })();
    // SAFETY: the command buffer was never submitted; the callbacks match the creation's.
    unsafe { device.raw.destroy_command_pool(pool, Some(&callbacks)) };
    let (held, rss_before, rss_after) = result?;

    let mib = |b: f64| b / (1 << 20) as f64;
    let mut out = String::new();
    if counts.allocations.load(Ordering::Relaxed) == 0 {
        out += "   command-buffer memory through VkAllocationCallbacks: not measurable on this driver \
                (it allocated nothing through the command pool's callbacks)\n";
    } else {
        out += &format!(
            "   command-buffer host memory, counted in the command pool's VkAllocationCallbacks: \
             {:.1} MiB for one {draws}-draw secondary ({:.0} bytes/draw, peak {:.1} MiB, {} allocations)\n",
            mib(held as f64),
            held as f64 / draws as f64,
            mib(counts.peak.load(Ordering::Relaxed) as f64),
            counts.allocations.load(Ordering::Relaxed)
        );
        out += &format!(
            "   per frame in flight that is ~{:.0} bytes per recorded draw; the renderer keeps 2 frames \
             in flight, so ~{:.1} MiB for two {draws}-draw frames\n",
            held as f64 / draws as f64,
            mib(2.0 * held as f64)
        );
    }
    match (rss_before, rss_after) {
        (Some(before), Some(after)) => {
            out += &format!(
                "   process RSS growth over recording that frame once (after a warm-up): {:.1} MiB\n",
                mib(after.saturating_sub(before) as f64)
            )
        }
        _ => out += "   process RSS growth: not measurable (no /proc/self/status)\n",
    }
    Ok(out)
}
