//! Light culling: when the frame's lights are clustered ([`LightLoop::Clustered`]), a transfer
//! pass zeroes the grid's counter and a compute pass lists each cluster's lights; every pass
//! that shades reads the lists (`p.res.clusters`). A frame that loops over every light has
//! neither, and the graph says why.

use super::{transfer, FramePass, PrepareFrame, Prepared};
use crate::error::VkResult;
use crate::passes::LightCull;
use crate::renderer::record::Recorder;
use crate::renderer::Renderer;
use ash::vk;
use coal_engine::display_list::Chunk;
use coal_engine::graph::{Access, BufferDesc, PassDef, PassKind};
use coal_engine::plan::{ClusterBuffers, LightLoop, ListSpec, Planner};

/// Lists each cluster's point and spot lights.
pub static LIGHT_CULL: PassDef = PassDef::compute("LightCull").omitted_when(
    "the lights are not clustered: none, one, or all reaching every cluster, or light_clusters=off",
);

/// The grid's clear and the culling pass.
pub(super) struct LightCulling;

impl FramePass for LightCulling {
    fn kinds(&self) -> &'static [&'static PassDef] {
        static KINDS: &[&PassDef] = &[&LIGHT_CULL];
        KINDS
    }

    fn declare(&self, p: &mut Planner) {
        let LightLoop::Clustered(grid) = &p.lights.shading else {
            let reason = p.lights.unculled.clone().unwrap_or_default();
            p.graph.omit("light culling", PassKind::new(&LIGHT_CULL), reason);
            return;
        };
        // The sizes are the slot's buffers' least: the executor binds its own, made to fit.
        let cells = 16 + 16 * grid.count() as u64;
        let mut grid_buffer =
            p.graph.import_buffer(BufferDesc::new("light grid", cells), Access::StorageRead);
        let entries = 4 * (grid.count() * p.lights.local().len()).max(1) as u64;
        let mut indices =
            p.graph.import_buffer(BufferDesc::new("light indices", entries), Access::StorageRead);
        let clear = PassKind::new(&transfer::CLEAR_BUFFER);
        p.graph.pass("clear light grid", clear, ListSpec::None).write(&mut grid_buffer, Access::TransferDst);
        (p.graph.pass("light culling", PassKind::new(&LIGHT_CULL), ListSpec::None))
            .write(&mut grid_buffer, Access::StorageWrite)
            .write(&mut indices, Access::StorageWrite);
        p.res.clusters = Some(ClusterBuffers { grid: grid_buffer, indices });
    }

    fn prepare(&self, r: &mut Renderer, f: &PrepareFrame, _index: usize) -> VkResult<Prepared> {
        let Some(constants) = f.cull else { return Ok(Prepared::default()) };
        if r.light_cull.is_none() {
            r.light_cull = Some(LightCull::new(&r.device, &r.shaders, &r.pipeline_cache)?);
        }
        let layout = r.light_cull.as_ref().map_or(vk::DescriptorSetLayout::null(), |c| c.set_layout.raw);
        let set = r.slots[f.slot].light_cull_set(&r.device, layout)?;
        Ok(Prepared { pipeline: None, sets: vec![set], constants: bytemuck::bytes_of(constants).to_vec() })
    }

    fn record(&self, cx: &Recorder, cmd: vk::CommandBuffer, _index: usize, prepared: &Prepared, _: &Chunk) {
        let constants = bytemuck::try_pod_read_unaligned(&prepared.constants).ok();
        if let (Some(cull), Some(Some(set)), Some(constants)) =
            (cx.light_cull, prepared.sets.first(), constants)
        {
            cull.record(cx.device, cmd, *set, &constants);
        }
    }
}
