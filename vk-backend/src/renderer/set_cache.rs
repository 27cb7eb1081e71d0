//! Descriptor sets a frame slot reuses from frame to frame.
//!
//! Allocating a frame's sets anew after `vkResetDescriptorPool` is legal, but some drivers keep a
//! little host memory per allocation for the life of the pool (lavapipe: about 19 bytes per
//! `vkAllocateDescriptorSets`), so a long session's memory grows without bound. A slot instead keeps
//! every set it ever allocated, per layout, and hands the same ones out again once its previous
//! frame has retired; the caller rewrites each set before use. After the first frames no set is
//! allocated at all (`coal bench soak` shows the resident memory flat).

use crate::context::Device;
use crate::error::VkResult;
use crate::pipelines::DescriptorPool;
use ash::vk;
use std::sync::{Arc, Mutex};

/// Sets of one layout: all that were ever needed in one frame, and how many this frame took.
struct LayoutSets {
    layout: vk::DescriptorSetLayout,
    sets: Vec<vk::DescriptorSet>,
    taken: usize,
}

/// A frame slot's descriptor sets, reused once the slot's previous frame retired.
pub(super) struct SetCache {
    inner: Mutex<Inner>,
    sets_per_pool: u32,
    sizes: Vec<vk::DescriptorPoolSize>,
    name: String,
    device: Arc<Device>,
}

struct Inner {
    /// Pools in allocation order; a new one is added when the last is full, none is ever reset.
    pools: Vec<DescriptorPool>,
    by_layout: Vec<LayoutSets>,
}

impl SetCache {
    /// A cache whose pools each hold `sets_per_pool` sets with the given descriptor counts.
    pub fn new(
        device: &Arc<Device>,
        sets_per_pool: u32,
        sizes: &[vk::DescriptorPoolSize],
        name: &str,
    ) -> VkResult<SetCache> {
        let first = DescriptorPool::new(device, sets_per_pool, sizes, &format!("{name} pool 0"))?;
        Ok(SetCache {
            inner: Mutex::new(Inner { pools: vec![first], by_layout: Vec::new() }),
            sets_per_pool,
            sizes: sizes.to_vec(),
            name: name.to_owned(),
            device: device.clone(),
        })
    }

    /// Makes every set available again: no submission may still use them.
    pub fn recycle(&mut self) {
        let inner = self.inner.get_mut().unwrap_or_else(|e| e.into_inner());
        for entry in &mut inner.by_layout {
            entry.taken = 0;
        }
    }

    /// A set of `layout` that no recording of this frame uses yet; its contents are stale until
    /// the caller writes them.
    pub fn take(&self, layout: vk::DescriptorSetLayout, name: &str) -> VkResult<vk::DescriptorSet> {
        let mut inner = self.inner.lock().unwrap_or_else(|e| e.into_inner());
        let index = match inner.by_layout.iter().position(|e| e.layout == layout) {
            Some(i) => i,
            None => {
                inner.by_layout.push(LayoutSets { layout, sets: Vec::new(), taken: 0 });
                inner.by_layout.len() - 1
            }
        };
        let (taken, have) = (inner.by_layout[index].taken, inner.by_layout[index].sets.len());
        if taken == have {
            let set = self.allocate(&mut inner.pools, layout, name)?;
            inner.by_layout[index].sets.push(set);
        }
        let entry = &mut inner.by_layout[index];
        entry.taken += 1;
        Ok(entry.sets[taken])
    }

    fn allocate(
        &self,
        pools: &mut Vec<DescriptorPool>,
        layout: vk::DescriptorSetLayout,
        name: &str,
    ) -> VkResult<vk::DescriptorSet> {
        let last = pools.last().expect("the cache starts with one pool");
        match last.allocate(layout, name) {
            Err(e) if e.is_pool_exhausted() => {
                let pool_name = format!("{} pool {}", self.name, pools.len());
                let pool = DescriptorPool::new(&self.device, self.sets_per_pool, &self.sizes, &pool_name)?;
                let set = pool.allocate(layout, name)?;
                pools.push(pool);
                Ok(set)
            }
            other => other,
        }
    }
}
