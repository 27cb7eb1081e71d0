//! Executing a planned frame: resolve the graph's images and buffers, let each pass's kind
//! prepare it (`kinds/`: pipelines, descriptor sets), record the drawing passes into
//! secondaries on the workers, then the primary (`primary.rs`: one batched barrier per pass
//! boundary, each pass's rendering scope with its secondaries, or its inline commands) and
//! submit it.

use super::kinds::{check_kinds, kind_of, recording, PrepareFrame, Prepared, Recording, FINITE_CHECK};
use super::record::{FrameImage, Recorder};
use super::ui::FrameUi;
use super::uniforms::frame_uniforms;
use super::{FrameStats, FrameTarget, Renderer, FRAMES_IN_FLIGHT};
use crate::error::{VkError, VkResult};
use crate::graph::map_format;
use crate::passes::light_cull::CullConstants;
use crate::passes::FiniteCheck;
use crate::resources::{Buffer, BufferDesc};
use crate::streaming::Staged;
use crate::sync::ImageAccess;
use ash::vk;
use coal_engine::display_list::Chunk;
use coal_engine::frame::FrameScene;
use coal_engine::graph::ResourceId;
use coal_engine::plan::Uploads;
use coal_engine::plan::{FramePlan, MAX_FINITE_CHECKS};
use rayon::prelude::*;
use std::collections::HashMap;

/// One recorded secondary: the pass index, the command buffer, the worker that recorded it.
pub(super) type Recorded = (usize, vk::CommandBuffer, usize);

impl Renderer {
    /// Records and submits a planned frame.
    pub fn execute(&mut self, frame: &FrameScene, plan: &FramePlan, target: &FrameTarget) -> VkResult<u64> {
        let slot = (self.frame % FRAMES_IN_FLIGHT as u64) as usize;
        let uploads = self.stage_uploads(slot, plan)?;
        let (meshes, textures) = uploads.indices();
        let result = self.record_and_submit(frame, plan, target, slot, uploads);
        if result.is_err() {
            // Whatever the frame was to render into the kept shadow maps may not be there.
            self.shadow_cache.forget();
            // Nothing of the frame ran: what it was to upload waits again.
            if let Some(scene) = self.scene.as_mut() {
                scene.give_back(&meshes, &textures);
            }
        }
        result
    }

    /// [`Renderer::execute`] once the frame's uploads are staged.
    fn record_and_submit(
        &mut self,
        frame: &FrameScene,
        plan: &FramePlan,
        target: &FrameTarget,
        slot: usize,
        uploads: Staged,
    ) -> VkResult<u64> {
        let size = (target.color.extent.width, target.color.extent.height);
        if !batch_of(&uploads).is_empty() {
            // A caster's mesh or alpha mask resident from now on draws what its face lacks.
            self.shadow_cache.forget();
        }
        let ui = self.prepare_ui(slot, plan, target)?;
        let (images, imported_before) = self.resolve_images(slot, plan, target, &uploads)?;
        // After resolve_images, which makes the kept maps (a new one holds nothing).
        let shadow_faces = self.shadow_cache.faces(plan, frame);
        let aspect = size.0 as f32 / size.1.max(1) as f32;
        let skybox = self.scene.as_ref().is_some_and(|s| s.skybox.is_some());
        let (layout, cull) = self.slots[slot].lights.write(&self.device, frame, plan)?;
        let uniforms = frame_uniforms(frame, plan, size, skybox, layout);
        self.slots[slot].uniforms.write(0, bytemuck::bytes_of(&uniforms));
        self.warn_light_cap(frame, plan);
        if plan.finite_checks.is_some() {
            self.prepare_finite_checks(slot)?;
        }
        let buffers = self.resolve_buffers(slot, plan, &uploads);
        let output = output_image(plan);
        let (instance_first, instance_time) = self.write_instances(slot, frame, plan)?;
        let prepared = self.prepare_passes(slot, plan, &images, (output, ui.as_ref()), cull.as_ref())?;
        // After prepare_passes, which hands the slot's sets out anew.
        let instance_set = self.slots[slot].instance_set(self.forward.instance_layout.raw)?;
        let capture = std::mem::take(&mut self.capture_requested);
        let recorder = Recorder {
            device: &self.device,
            plan,
            images: &images,
            buffers: &buffers,
            prepared: &prepared,
            instances: (instance_set, &instance_first),
            skipped: &shadow_faces.skipped,
            forward: &self.forward,
            shadow: &self.shadow,
            post: &self.post,
            deferred: &self.deferred,
            finite: self.finite.as_ref(),
            light_cull: self.light_cull.as_ref(),
            world_from_clip: frame.camera.view_projection(aspect).inverse(),
            ui: ui.as_ref().zip(self.ui.pass()),
            gpu: self.scene.as_ref(),
            uploads: &uploads,
            pools: &self.worker_pools[slot],
            profiler: &self.profiler,
        };
        let (recorded, record_time) = record_secondaries(&self.workers, &recorder)?;
        let mut stats = FrameStats {
            record_time,
            instance_time,
            uploads: batch_of(&uploads),
            pending: self.pending_uploads(),
            shadow_faces_cached: shadow_faces.skipped_count(),
            ..FrameStats::default()
        };
        let mut workers: Vec<usize> = recorded.iter().map(|r| r.2).collect();
        workers.sort_unstable();
        workers.dedup();
        stats.workers_used = workers.len();
        let primary = super::primary::Primary {
            recorder: &recorder,
            transients: &self.transients[self.transient_set(slot).0],
            shared_transients: self.share_transients,
            recorded: &recorded,
            imported_before: &imported_before,
            output,
            capture,
            frame: self.frame,
        };
        let (cmd, captures) = primary.record(&mut self.slots[slot], target, &mut stats)?;
        if capture {
            self.captures_in_flight[slot] = Some(captures);
        }
        let value = self.submit(cmd, plan, target)?;
        self.slots[slot].submitted = value;
        self.stream.submitted(value);
        self.ui_submitted(value, target);
        self.histories_submitted(plan);
        self.shadow_cache.submitted(plan, shadow_faces, capture);
        self.frame += 1;
        self.stats = stats;
        self.last_finite =
            plan.finite_checks.as_ref().map(|(_, images)| (finite_writers(plan, images), slot));
        Ok(value)
    }

    /// Takes the meshes and textures `plan` uploads from the scene's queues and stages their
    /// bytes, then lets the scene's material sets of slot `slot` (whose last frame has
    /// finished) show every texture resident from this frame on.
    fn stage_uploads(&mut self, slot: usize, plan: &FramePlan) -> VkResult<Staged> {
        let _span = self.profiler.span("stage scene uploads");
        let planned = &plan.uploads;
        let batch = Uploads { meshes: planned.meshes.len() as u32, textures: planned.textures.len() as u32 };
        let (meshes, textures) = self.scene.as_mut().map_or_else(Default::default, |s| s.take_uploads(batch));
        let taken: (Vec<usize>, Vec<usize>) =
            (meshes.iter().map(|m| m.index).collect(), textures.iter().map(|t| t.index).collect());
        let staged = if (meshes.len(), textures.len()) != (planned.meshes.len(), planned.textures.len()) {
            Err(VkError::Graph(format!(
                "the plan uploads {batch:?} but the scene had {} meshes and {} textures waiting: \
                 plan the frame after the last Renderer::upload",
                meshes.len(),
                textures.len()
            )))
        } else {
            self.stream.stage(&self.device, meshes, textures)
        };
        if let Some(scene) = self.scene.as_mut() {
            if staged.is_err() {
                scene.give_back(&taken.0, &taken.1);
            }
            scene.begin_slot(&self.device, slot);
        }
        staged
    }

    /// Writes the frame's instance data into slot `slot`'s buffers (its previous frame has
    /// retired); returns where each pass's instances start, and the time it took.
    fn write_instances(
        &mut self,
        slot: usize,
        frame: &FrameScene,
        plan: &FramePlan,
    ) -> VkResult<(Vec<u32>, std::time::Duration)> {
        let _span = self.profiler.span("write instances");
        let started = std::time::Instant::now();
        let first = self.slots[slot].instances.write(frame, &plan.lists, Some(&self.workers))?;
        Ok((first, started.elapsed()))
    }

    /// Every pass's pipeline, sets and constants, from its kind, on this thread before any
    /// recording (the workers only read them).
    fn prepare_passes(
        &mut self,
        slot: usize,
        plan: &FramePlan,
        images: &HashMap<ResourceId, FrameImage>,
        (output, ui): (Option<ResourceId>, Option<&FrameUi>),
        cull: Option<&CullConstants>,
    ) -> VkResult<Vec<Prepared>> {
        check_kinds(plan).map_err(VkError::Graph)?;
        self.slots[slot].reset_descriptors();
        let frame_set = self.frame_set(slot, plan, images)?;
        let output = output.and_then(|o| images.get(&o));
        let f = PrepareFrame { slot, plan, images, frame_set, cull, output, ui };
        (plan.graph.passes.iter().enumerate())
            .map(|(i, pass)| kind_of(&pass.kind).prepare(self, &f, i))
            .collect()
    }

    /// Every graph image of `plan`: the UI's imports (window, textures), the histories' halves
    /// and the scene textures `uploads` fills, the target for the imported output, the
    /// transients (the slot's set, or the shared one) otherwise; and each imported image's use
    /// before the frame.
    fn resolve_images(
        &mut self,
        slot_index: usize,
        plan: &FramePlan,
        target: &FrameTarget,
        uploads: &Staged,
    ) -> VkResult<ImagesAndAccesses> {
        let mut before = HashMap::new();
        let output = (target.color.extent.width, target.color.extent.height);
        let mut outside = self.ui_images(plan, target);
        outside.extend(upload_images(plan, uploads));
        outside.extend(self.history_images(plan, output)?);
        outside.extend(self.shadow_images(plan)?);
        let (set, owner) = self.transient_set(slot_index);
        if self.share_transients {
            // Per-slot sets left from before sharing was switched on go (retired once unused).
            self.transients.iter_mut().skip(1).for_each(|t| *t = Default::default());
        }
        let transients = &mut self.transients[set];
        transients.prepare(&self.device, &plan.graph, output, &owner, self.alias_transients, &[])?;
        let mut images = HashMap::new();
        for (id, image, access) in outside {
            images.insert(id, image);
            before.insert(id, access);
        }
        for (id, desc, imported) in &plan.graph.images {
            if images.contains_key(id) {
                continue;
            }
            let image = if *imported {
                before.insert(*id, target.before);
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
        Ok((images, before))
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

    /// Every graph buffer of `plan`: the slot's finite-check counters, the UI's screenshot and
    /// the buffers of the meshes `uploads` fills (all imported).
    fn resolve_buffers(
        &self,
        slot: usize,
        plan: &FramePlan,
        uploads: &Staged,
    ) -> HashMap<ResourceId, vk::Buffer> {
        let counts = plan.finite_checks.as_ref().map(|(id, _)| *id);
        let mut buffers: HashMap<ResourceId, vk::Buffer> = (plan.graph.buffers.iter())
            .filter(|(id, _)| Some(*id) == counts)
            .filter_map(|(id, _)| Some((*id, self.slots[slot].finite_counts.as_ref()?.raw)))
            .collect();
        buffers.extend(self.ui_buffers(plan));
        if let Some(ids) = plan.clusters {
            buffers.extend(ids.into_iter().zip(self.slots[slot].lights.cluster_buffers()));
        }
        for (ids, mesh) in plan.uploads.meshes.iter().zip(&uploads.meshes) {
            buffers.extend(ids.iter().copied().zip([mesh.gpu.vertices.raw, mesh.gpu.indices.raw]));
        }
        buffers
    }

    /// Warns once that the frame shades fewer lights than reach its view, until a frame shades
    /// all of them again.
    fn warn_light_cap(&mut self, frame: &FrameScene, plan: &FramePlan) {
        let dropped = plan.lights.over_cap;
        if dropped > 0 && !self.warned_light_cap {
            tracing::warn!(
                "{} of the scene's {} lights reach the view; frames shade the {} that matter most (at most {})",
                plan.lights.order.len() + dropped,
                frame.lights.len(),
                plan.lights.order.len(),
                coal_engine::plan::MAX_LIGHTS
            );
        }
        self.warned_light_cap = dropped > 0;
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

/// Records every drawing pass into secondaries on the workers, passes concurrently (a
/// chunked kind's display list in chunks); returns them with the wall time of the recording.
fn record_secondaries(
    workers: &rayon::ThreadPool,
    recorder: &Recorder,
) -> VkResult<(Vec<Recorded>, std::time::Duration)> {
    let plan = recorder.plan;
    let mut jobs: Vec<(usize, Chunk)> = Vec::new();
    for (i, (pass, list)) in plan.graph.passes.iter().zip(&plan.lists).enumerate() {
        if recorder.is_skipped(i) {
            continue;
        }
        match recording(pass) {
            Recording::Chunked => {
                let chunks = list.chunks(list.chunk_count(workers.current_num_threads()));
                jobs.extend(chunks.into_iter().map(|c| (i, c)));
            }
            Recording::Secondary => jobs.push((i, whole_list(list))),
            Recording::Inline | Recording::Nothing => {}
        }
    }
    for pools in recorder.pools {
        pools.lock().unwrap_or_else(|e| e.into_inner()).reset(recorder.device)?;
    }
    let recording = std::time::Instant::now();
    let recorded = workers.install(|| {
        // One job per task: rayon otherwise runs a few adjacent jobs as one sequential piece,
        // and the forward pass's chunks, which sit next to each other, ended up recorded one
        // after the other on the same worker.
        jobs.par_iter()
            .with_max_len(1)
            .map(|(pass, chunk)| recorder.record(*pass, chunk))
            .collect::<VkResult<Vec<_>>>()
    })?;
    Ok((recorded, recording.elapsed()))
}

/// The whole of a display list as one chunk.
pub(super) fn whole_list(list: &coal_engine::display_list::DisplayList) -> Chunk {
    Chunk { commands: 0..list.commands.len(), initial: Default::default() }
}

/// The images of the frame's texture uploads, by graph id: new, so undefined before.
fn upload_images<'a>(
    plan: &'a FramePlan,
    uploads: &'a Staged,
) -> impl Iterator<Item = (ResourceId, FrameImage, ImageAccess)> + 'a {
    plan.uploads.textures.iter().zip(&uploads.textures).map(|(id, t)| {
        let image = FrameImage {
            image: t.image.raw,
            view: t.image.view,
            extent: t.image.extent(),
            format: t.image.desc.format,
            imported: true,
            subresource: None,
        };
        (*id, image, ImageAccess::Undefined)
    })
}

/// How many meshes and textures `staged` holds.
fn batch_of(staged: &Staged) -> Uploads {
    Uploads { meshes: staged.meshes.len() as u32, textures: staged.textures.len() as u32 }
}

/// A frame's images by graph id, and how each imported one was used before the frame.
type ImagesAndAccesses = (HashMap<ResourceId, FrameImage>, HashMap<ResourceId, ImageAccess>);

/// The graph's imported output: the imported image that is neither the UI's, nor a history,
/// nor a scene texture being uploaded, nor a kept shadow map.
fn output_image(plan: &FramePlan) -> Option<ResourceId> {
    let ui = plan.ui.as_ref();
    let is_ui = |id: &ResourceId| ui.is_some_and(|u| u.window == *id || u.textures.contains(id));
    let is_history =
        |id: &ResourceId| plan.graph.histories.iter().any(|h| h.previous == *id || h.current == *id);
    let is_upload = |id: &ResourceId| plan.uploads.textures.contains(id);
    let is_kept = |id: &ResourceId| plan.shadow_maps.contains(id);
    (plan.graph.images.iter())
        .find(|(id, _, imported)| {
            *imported && !is_ui(id) && !is_history(id) && !is_upload(id) && !is_kept(id)
        })
        .map(|(id, _, _)| *id)
}

/// For each finite check of `plan` (counter i checks `images[i]`), the image's last writer
/// before the check, and the counter.
fn finite_writers(plan: &FramePlan, images: &[ResourceId]) -> Vec<(String, usize)> {
    let passes = &plan.graph.passes;
    (passes.iter().enumerate())
        .filter(|(_, p)| p.kind.is(&FINITE_CHECK))
        .map(|(at, p)| (at, p.kind.param(0) as usize))
        .filter_map(|(at, index)| {
            let image = *images.get(index)?;
            let writer = passes[..at].iter().rev().find(|w| w.writes.iter().any(|(r, _)| *r == image))?;
            Some((writer.name.clone(), index))
        })
        .collect()
}
