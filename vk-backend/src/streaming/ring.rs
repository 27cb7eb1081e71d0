//! The staging ring: one persistent host-visible buffer that texture uploads are written into,
//! handed out front to back and freed a frame at a time, once the device has finished the frame
//! that copied out of it.

use crate::context::Device;
use crate::error::VkResult;
use crate::resources::{Buffer, BufferDesc};
use ash::vk;
use std::collections::VecDeque;
use std::sync::Arc;

/// The bookkeeping of a ring of `capacity` bytes, apart from any buffer. Positions only grow
/// (a byte's offset in the buffer is its position modulo the capacity), so a full ring and an
/// empty one differ: `head - tail` bytes are in use.
#[derive(Debug)]
pub(crate) struct RingSpace {
    capacity: u64,
    /// Where the next allocation goes.
    head: u64,
    /// The oldest byte a frame in flight may still read.
    tail: u64,
    /// Per submitted frame with allocations: its timeline value and the head when it closed.
    frames: VecDeque<(u64, u64)>,
}

impl RingSpace {
    /// An empty ring of `capacity` bytes.
    pub(crate) fn new(capacity: u64) -> RingSpace {
        RingSpace { capacity, head: 0, tail: 0, frames: VecDeque::new() }
    }

    /// Room for `size` bytes at a multiple of `align`: their offset in the buffer, or `None`
    /// while the frames in flight hold too much of the ring (or `size` exceeds it). An
    /// allocation never wraps round the end: the bytes left there are skipped.
    pub(crate) fn alloc(&mut self, size: u64, align: u64) -> Option<u64> {
        if size == 0 || size > self.capacity {
            return None;
        }
        let mut start = self.head.next_multiple_of(align.max(1));
        if start % self.capacity + size > self.capacity {
            start = start.next_multiple_of(self.capacity);
        }
        if start + size > self.tail + self.capacity {
            return None;
        }
        self.head = start + size;
        Some(start % self.capacity)
    }

    /// Ends the current frame's allocations: they are freed once submission `value` finishes.
    pub(crate) fn close_frame(&mut self, value: u64) {
        let last = self.frames.back().map_or(self.tail, |&(_, end)| end);
        if self.head > last {
            self.frames.push_back((value, self.head));
        }
    }

    /// Frees the allocations of every frame up to submission `completed`.
    pub(crate) fn retire(&mut self, completed: u64) {
        while let Some(&(value, end)) = self.frames.front() {
            if value > completed {
                break;
            }
            self.tail = end;
            self.frames.pop_front();
        }
    }

    /// Bytes the frames in flight and the current one hold.
    #[cfg(test)]
    pub(crate) fn in_use(&self) -> u64 {
        self.head - self.tail
    }
}

/// [`RingSpace`] over a mapped buffer.
pub(crate) struct StagingRing {
    /// The buffer copies read from.
    pub(crate) buffer: Buffer,
    /// What of it is free.
    pub(crate) space: RingSpace,
}

impl StagingRing {
    /// A ring of `capacity` bytes of host-visible memory.
    pub(crate) fn new(device: &Arc<Device>, capacity: u64) -> VkResult<StagingRing> {
        let desc =
            BufferDesc::upload(capacity, vk::BufferUsageFlags::TRANSFER_SRC).name("texture staging ring");
        Ok(StagingRing { buffer: Buffer::new(device, desc)?, space: RingSpace::new(capacity) })
    }
}

#[cfg(test)]
mod tests {
    use super::RingSpace;

    #[test]
    fn allocations_are_aligned_and_wait_for_the_frame_that_read_them() {
        let mut ring = RingSpace::new(100);
        assert_eq!(ring.alloc(30, 16), Some(0));
        assert_eq!(ring.alloc(30, 16), Some(32));
        ring.close_frame(1);
        // 62 bytes are held by frame 1: 40 more would overlap them.
        assert_eq!(ring.alloc(40, 16), None, "the end is too short and the start is in use");
        ring.retire(0);
        assert_eq!(ring.alloc(40, 16), None, "frame 1 has not finished");
        ring.retire(1);
        assert_eq!(ring.in_use(), 0);
        assert_eq!(ring.alloc(40, 16), Some(0), "skips the 36 bytes at the end, wraps to the start");
        assert_eq!(ring.in_use(), 2 + 36 + 40, "padding and the skipped end count until the frame retires");
    }

    #[test]
    fn a_full_ring_frees_frames_in_order_and_refuses_what_can_never_fit() {
        let mut ring = RingSpace::new(64);
        assert_eq!(ring.alloc(65, 1), None);
        assert_eq!(ring.alloc(0, 1), None);
        for value in 1..=4 {
            assert_eq!(ring.alloc(16, 16), Some((value - 1) * 16));
            ring.close_frame(value);
        }
        assert_eq!(ring.alloc(1, 1), None, "every byte is in flight");
        ring.retire(2);
        assert_eq!(ring.alloc(32, 16), Some(0), "frames 1 and 2 gave back the first 32 bytes");
        assert_eq!(ring.alloc(1, 1), None);
        ring.close_frame(5);
        ring.close_frame(6);
        ring.retire(6);
        assert_eq!(ring.in_use(), 0, "a frame with no allocations closes nothing");
    }
}
