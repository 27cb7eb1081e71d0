//! Executing a planned frame: resolve the graph's images, write uniforms and descriptor sets,
//! record every pass's display-list chunks into secondaries on the workers, then record the
//! primary (`primary.rs`: one batched barrier per pass boundary, each pass's rendering scope and
//! secondaries) and submit it.

use super::record::{attachment_formats, has_attachments, post_shader, FrameImage, Recorder};
use super::sets::FrameSets;
use super::uniforms::frame_uniforms;
use super::{FrameStats, FrameTarget, Renderer, FRAMES_IN_FLIGHT};
use crate::error::VkResult;
use crate::graph::map_format;
use crate::passes::FiniteCheck;
use crate::resources::{Buffer, BufferDesc};
use ash::vk;
use coal_engine::display_list::Chunk;
use coal_engine::frame::FrameScene;
use coal_engine::graph::{PassKind, ResourceId};
use coal_engine::plan::{FramePlan, MAX_FINITE_CHECKS};
use rayon::prelude::*;
use std::collections::HashMap;

/// What this frame's recording reads besides the plan: resolved images, pipelines, descriptor
/// sets, and the inverse camera matrix the deferred passes reconstruct positions with.
pub(super) struct FrameResources<'a> {
    pub(super) images: &'a HashMap<ResourceId, FrameImage>,
    pub(super) buffers: &'a HashMap<ResourceId, vk::Buffer>,
    pub(super) pipelines: &'a HashMap<usize, vk::Pipeline>,
    pub(super) sets: &'a FrameSets,
    pub(super) world_from_clip: glam::Mat4,
}

/// One recorded secondary: the pass index, the command buffer, the worker that recorded it.
pub(super) type Recorded = (usize, vk::CommandBuffer, usize);

impl Renderer {
    /// Records and submits a planned frame.
    pub fn execute(&mut self, frame: &FrameScene, plan: &FramePlan, target: &FrameTarget) -> VkResult<u64> {
        let slot = (self.frame % FRAMES_IN_FLIGHT as u64) as usize;
        let output = (target.color.extent.width, target.color.extent.height);
        let images = self.resolve_images(slot, plan, target)?;
        let aspect = output.0 as f32 / output.1.max(1) as f32;
        let skybox = self.scene.as_ref().is_some_and(|s| s.skybox.is_some());
        let uniforms = frame_uniforms(frame, plan, aspect, skybox);
        self.slots[slot].uniforms.write(0, bytemuck::bytes_of(&uniforms));
        if plan.finite_checks.is_some() {
            self.prepare_finite_checks(slot)?;
        }
        let buffers = self.resolve_buffers(slot, plan);
        let sets = self.frame_sets(slot, plan, &images)?;
        let pipelines = self.pass_pipelines(plan, &images)?;
        let resources = FrameResources {
            images: &images,
            buffers: &buffers,
            pipelines: &pipelines,
            sets: &sets,
            world_from_clip: frame.camera.view_projection(aspect).inverse(),
        };
        let (recorded, record_time) = self.record_secondaries(slot, frame, plan, &resources)?;
        let mut stats = FrameStats { record_time, ..FrameStats::default() };
        let mut workers: Vec<usize> = recorded.iter().map(|r| r.2).collect();
        workers.sort_unstable();
        workers.dedup();
        stats.workers_used = workers.len();
        let cmd = self.record_primary(slot, plan, &resources, &recorded, target, &mut stats)?;
        let value = self.submit(cmd, plan, target)?;
        self.slots[slot].submitted = value;
        self.frame += 1;
        self.stats = stats;
        self.last_finite =
            plan.finite_checks.as_ref().map(|(_, images)| (finite_writers(plan, images), slot));
        Ok(value)
    }

    /// Every graph image of `plan`: the target for the imported output, the slot's transients
    /// otherwise.
    fn resolve_images(
        &mut self,
        slot_index: usize,
        plan: &FramePlan,
        target: &FrameTarget,
    ) -> VkResult<HashMap<ResourceId, FrameImage>> {
        let output = (target.color.extent.width, target.color.extent.height);
        let transients = &mut self.slots[slot_index].transients;
        transients.prepare(&self.device, &plan.graph, output, slot_index, self.alias_transients, &[])?;
        let mut images = HashMap::new();
        for (id, desc, imported) in &plan.graph.images {
            let image = if *imported {
                FrameImage {
                    image: target.color.image,
                    view: target.color.view,
                    extent: target.color.extent,
                    format: target.color.format,
                    imported: true,
                    subresource: None,
                }
            } else if let Some((_, sub)) = plan.graph.subresources.iter().find(|(v, _)| v == id) {
                let (Some(image), Some((view, extent))) =
                    (transients.get(sub.image), transients.subresource(*id))
                else {
                    continue;
                };
                FrameImage {
                    image: image.raw,
                    view,
                    extent,
                    format: map_format(desc.format),
                    imported: false,
                    subresource: Some((sub.mip, sub.layer)),
                }
            } else {
                let Some(image) = transients.get(*id) else { continue };
                FrameImage {
                    image: image.raw,
                    view: image.view,
                    extent: image.extent(),
                    format: map_format(desc.format),
                    imported: false,
                    subresource: None,
                }
            };
            images.insert(*id, image);
        }
        Ok(images)
    }

    /// The finite check's pipeline and the slot's counters, made on first use.
    fn prepare_finite_checks(&mut self, slot: usize) -> VkResult<()> {
        if self.finite.is_none() {
            self.finite = Some(FiniteCheck::new(&self.device, &self.shaders, &self.pipeline_cache)?);
        }
        if self.slots[slot].finite_counts.is_none() {
            let mut desc = BufferDesc::readback(4 * MAX_FINITE_CHECKS as u64)
                .name(format!("finite counts (slot {slot})"));
            desc.usage |= vk::BufferUsageFlags::STORAGE_BUFFER;
            self.slots[slot].finite_counts = Some(Buffer::new(&self.device, desc)?);
        }
        Ok(())
    }

    /// Every graph buffer of `plan`: the slot's finite-check counters are the one imported.
    fn resolve_buffers(&self, slot: usize, plan: &FramePlan) -> HashMap<ResourceId, vk::Buffer> {
        let counts = plan.finite_checks.as_ref().map(|(id, _)| *id);
        (plan.graph.buffers.iter())
            .filter(|(id, _)| Some(*id) == counts)
            .filter_map(|(id, _)| Some((*id, self.slots[slot].finite_counts.as_ref()?.raw)))
            .collect()
    }

    /// Each drawing pass's pipeline, created before recording (the workers only read them); the
    /// lit ones in the shader variant with just this frame's shadow filters.
    fn pass_pipelines(
        &mut self,
        plan: &FramePlan,
        images: &HashMap<ResourceId, FrameImage>,
    ) -> VkResult<HashMap<usize, vk::Pipeline>> {
        let filters = crate::passes::forward::shadow_variant(plan);
        let mut pipelines = HashMap::new();
        for (i, pass) in plan.graph.passes.iter().enumerate() {
            let (colors, _) = attachment_formats(pass, images);
            let (shaders, cache) = (&self.shaders, &self.pipeline_cache);
            let pipeline = match (&pass.kind, post_shader(&pass.kind), colors.first().copied()) {
                (PassKind::Forward, _, Some(f)) => Some(self.forward.pipeline(shaders, cache, f, filters)?),
                (PassKind::Transparent, _, Some(f)) => {
                    Some(self.forward.transparent_pipeline(shaders, cache, f, filters)?)
                }
                (PassKind::GBuffer, _, _) => Some(self.forward.gbuffer_pipeline(shaders, cache, &colors)?),
                (PassKind::Lighting, _, Some(f)) => Some(self.deferred.pipeline(shaders, cache, f, filters)?),
                (PassKind::Skybox, _, Some(f)) => Some(self.deferred.sky_pipeline(shaders, cache, f)?),
                (_, Some(shader), Some(f)) => Some(self.post.pipeline(cache, shader, f)?),
                _ => None,
            };
            if let Some(p) = pipeline {
                pipelines.insert(i, p);
            }
        }
        Ok(pipelines)
    }

    /// Records every pass's chunks into secondaries on the workers, passes concurrently; returns
    /// them with the wall time of the recording itself.
    fn record_secondaries(
        &self,
        slot: usize,
        frame: &FrameScene,
        plan: &FramePlan,
        resources: &FrameResources,
    ) -> VkResult<(Vec<Recorded>, std::time::Duration)> {
        let workers = self.workers.current_num_threads();
        let mut jobs: Vec<(usize, Chunk)> = Vec::new();
        for (i, (pass, list)) in plan.graph.passes.iter().zip(&plan.lists).enumerate() {
            if !has_attachments(pass) {
                continue;
            }
            match pass.kind {
                PassKind::Forward | PassKind::GBuffer | PassKind::Transparent | PassKind::Shadow { .. } => {
                    jobs.extend(list.chunks(list.chunk_count(workers)).into_iter().map(|c| (i, c)))
                }
                _ => jobs.push((i, Chunk { commands: 0..list.commands.len(), initial: Default::default() })),
            }
        }
        for pools in &self.worker_pools[slot] {
            pools.lock().unwrap_or_else(|e| e.into_inner()).reset(&self.device)?;
        }
        let recorder = Recorder {
            device: &self.device,
            plan,
            frame,
            images: resources.images,
            pipelines: resources.pipelines,
            sets: resources.sets,
            forward: &self.forward,
            shadow: &self.shadow,
            post: &self.post,
            deferred: &self.deferred,
            world_from_clip: resources.world_from_clip,
            gpu: self.scene.as_ref(),
            pools: &self.worker_pools[slot],
            profiler: &self.profiler,
        };
        let recording = std::time::Instant::now();
        let recorded = self.workers.install(|| {
            // One job per task: rayon otherwise runs a few adjacent jobs as one sequential
            // piece, and the forward pass's chunks, which sit next to each other, ended up
            // recorded one after the other on the same worker.
            jobs.par_iter()
                .with_max_len(1)
                .map(|(pass, chunk)| recorder.record(*pass, chunk))
                .collect::<VkResult<Vec<_>>>()
        })?;
        Ok((recorded, recording.elapsed()))
    }

    /// Submits the frame's primary, waiting on and signalling the target's semaphores.
    fn submit(&mut self, cmd: vk::CommandBuffer, plan: &FramePlan, target: &FrameTarget) -> VkResult<u64> {
        let waits: Vec<_> = (target.wait.iter())
            .map(|&s| {
                vk::SemaphoreSubmitInfo::default()
                    .semaphore(s)
                    .stage_mask(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT)
            })
            .collect();
        let signals: Vec<_> = (target.signal.iter())
            .map(|&s| {
                vk::SemaphoreSubmitInfo::default()
                    .semaphore(s)
                    .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)
            })
            .collect();
        let last_pass = plan.graph.passes.last().map_or("frame", |p| p.name.as_str());
        let _span = self.profiler.span("submit");
        self.device.submit(&[cmd], &waits, &signals, last_pass)
    }
}

/// For each finite check of `plan` (counter i checks `images[i]`), the image's last writer
/// before the check, and the counter.
fn finite_writers(plan: &FramePlan, images: &[ResourceId]) -> Vec<(String, usize)> {
    let passes = &plan.graph.passes;
    (passes.iter().enumerate())
        .filter_map(|(at, p)| match p.kind {
            PassKind::FiniteCheck { index } => Some((at, index as usize)),
            _ => None,
        })
        .filter_map(|(at, index)| {
            let image = *images.get(index)?;
            let writer = passes[..at].iter().rev().find(|w| w.writes.iter().any(|(r, _)| *r == image))?;
            Some((writer.name.clone(), index))
        })
        .collect()
}
