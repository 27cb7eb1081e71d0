//! The frame loop on the device: per-slot command buffers and uniforms, depth buffers, and the
//! forward pass recorded into a target with the barriers around it.

mod gpu_scene;

pub use gpu_scene::{GpuMesh, GpuScene};

use crate::context::Device;
use crate::error::{VkError, VkResult};
use crate::passes::forward::{ForwardPass, FrameUniforms, GpuLight, MAX_LIGHTS};
use crate::pipelines::{DescriptorPool, PipelineCache};
use crate::resources::{full_range, Buffer, BufferDesc, Image, ImageDesc};
use crate::shaders::ShaderLibrary;
use crate::sync::{image_barrier, image_barrier_raw, ImageAccess};
use crate::targets::{ColorTarget, COLOR_RANGE, DEPTH_FORMAT};
use ash::vk;
use coal_engine::frame::{FrameScene, SceneAssets};
use std::sync::Arc;

/// Frames that may be in flight at once: the CPU records frame N+1 while the device runs N.
pub const FRAMES_IN_FLIGHT: usize = 2;

/// Where one frame goes and how it is synchronised with its surroundings.
#[derive(Clone, Copy, Debug)]
pub struct FrameTarget {
    /// The colour image.
    pub color: ColorTarget,
    /// How the image was used before this frame.
    pub before: ImageAccess,
    /// How it is used after (readback, presentation, sampling).
    pub after: ImageAccess,
    /// A binary semaphore to wait on before writing colour (a swapchain acquire).
    pub wait: Option<vk::Semaphore>,
    /// A binary semaphore to signal when done (for presentation).
    pub signal: Option<vk::Semaphore>,
}

/// Resources of one frame in flight, reused once that frame's submission retired.
struct FrameSlot {
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    uniforms: Buffer,
    frame_set: vk::DescriptorSet,
    depth: Option<Image>,
    submitted: u64,
}

/// Renders [`FrameScene`]s of one uploaded [`SceneAssets`] into colour targets.
pub struct Renderer {
    device: Arc<Device>,
    /// The shader library the passes were built from.
    pub shaders: ShaderLibrary,
    /// The pipeline cache (saved to disk when dropped).
    pub pipeline_cache: PipelineCache,
    forward: ForwardPass,
    scene: Option<GpuScene>,
    slots: Vec<FrameSlot>,
    _frame_pool: DescriptorPool,
    frame: u64,
}

impl Renderer {
    /// Compiles the passes (through the shader and pipeline caches) and creates the per-slot
    /// resources.
    pub fn new(
        device: &Arc<Device>,
        shaders: ShaderLibrary,
        pipeline_cache: PipelineCache,
    ) -> VkResult<Renderer> {
        let forward = ForwardPass::new(device, &shaders)?;
        let frame_pool = DescriptorPool::new(
            device,
            FRAMES_IN_FLIGHT as u32,
            &[vk::DescriptorPoolSize {
                ty: vk::DescriptorType::UNIFORM_BUFFER,
                descriptor_count: FRAMES_IN_FLIGHT as u32,
            }],
            "frame descriptor pool",
        )?;
        let mut slots = Vec::with_capacity(FRAMES_IN_FLIGHT);
        for i in 0..FRAMES_IN_FLIGHT {
            // SAFETY: plain object creation; the pool is used only by the thread recording slot i.
            let pool = unsafe {
                device.raw.create_command_pool(
                    &vk::CommandPoolCreateInfo::default()
                        .queue_family_index(device.queue_family)
                        .flags(vk::CommandPoolCreateFlags::TRANSIENT),
                    None,
                )
            }
            .map_err(VkError::call("vkCreateCommandPool"))?;
            device.set_name(pool, &format!("frame slot {i} command pool"));
            let cmd = unsafe {
                device.raw.allocate_command_buffers(
                    &vk::CommandBufferAllocateInfo::default()
                        .command_pool(pool)
                        .level(vk::CommandBufferLevel::PRIMARY)
                        .command_buffer_count(1),
                )
            }
            .map_err(VkError::call("vkAllocateCommandBuffers"))?[0];
            device.set_name(cmd, &format!("frame slot {i} commands"));
            let uniforms = Buffer::new(
                device,
                BufferDesc::upload(
                    std::mem::size_of::<FrameUniforms>() as u64,
                    vk::BufferUsageFlags::UNIFORM_BUFFER,
                )
                .name(format!("frame uniforms (slot {i})")),
            )?;
            let frame_set =
                frame_pool.allocate(forward.frame_layout.raw, &format!("frame set (slot {i})"))?;
            let info = [vk::DescriptorBufferInfo { buffer: uniforms.raw, offset: 0, range: vk::WHOLE_SIZE }];
            let write = vk::WriteDescriptorSet::default()
                .dst_set(frame_set)
                .dst_binding(0)
                .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
                .buffer_info(&info);
            // SAFETY: the set is new and unused.
            unsafe { device.raw.update_descriptor_sets(&[write], &[]) };
            slots.push(FrameSlot { pool, cmd, uniforms, frame_set, depth: None, submitted: 0 });
        }
        Ok(Renderer {
            device: device.clone(),
            shaders,
            pipeline_cache,
            forward,
            scene: None,
            slots,
            _frame_pool: frame_pool,
            frame: 0,
        })
    }

    /// The device.
    pub fn device(&self) -> &Arc<Device> {
        &self.device
    }

    /// Uploads the meshes, textures and materials frames will refer to, replacing any previous
    /// scene (retired once the frames using it are done).
    pub fn upload(&mut self, assets: &SceneAssets) -> VkResult<()> {
        self.scene = Some(GpuScene::upload(&self.device, assets, self.forward.material_layout.raw)?);
        Ok(())
    }

    /// Creates the pipeline for a colour format ahead of the first frame (start-up timing).
    pub fn prepare(&mut self, format: vk::Format) -> VkResult<()> {
        self.forward.pipeline(&self.pipeline_cache, format).map(|_| ())
    }

    /// Waits until the next frame slot's previous frame has retired and returns the slot index
    /// (used to pick the swapchain's acquire semaphore).
    pub fn begin_frame(&mut self) -> VkResult<usize> {
        let slot = (self.frame % FRAMES_IN_FLIGHT as u64) as usize;
        self.device.wait_for(self.slots[slot].submitted)?;
        Ok(slot)
    }

    /// Records and submits one frame of `scene` into `target`; returns the submission's
    /// timeline value. Call [`Renderer::begin_frame`] first.
    pub fn render(&mut self, scene: &FrameScene, target: &FrameTarget) -> VkResult<u64> {
        let slot_index = (self.frame % FRAMES_IN_FLIGHT as u64) as usize;
        let extent = target.color.extent;
        let aspect = extent.width as f32 / extent.height.max(1) as f32;
        let camera = &scene.camera;
        let mut lights = [GpuLight::default(); MAX_LIGHTS];
        let mut light_count = 0;
        for light in scene.lights.iter().filter(|l| l.radiance.is_finite() && l.direction.is_finite()) {
            if light_count == MAX_LIGHTS {
                tracing::warn!(
                    "{} lights in the scene; the forward pass shades the first {MAX_LIGHTS}",
                    scene.lights.len()
                );
                break;
            }
            lights[light_count] = GpuLight::new(light);
            light_count += 1;
        }
        let uniforms = FrameUniforms {
            view_proj: camera.view_projection(aspect).to_cols_array_2d(),
            camera_pos: camera.eye.extend(1.0).into(),
            sky_ambient: scene.sky_ambient.extend(1.0).into(),
            ground_ambient: scene.ground_ambient.extend(1.0).into(),
            light_count: [light_count as u32, 0, 0, 0],
            lights,
        };
        let pipeline = self.forward.pipeline(&self.pipeline_cache, target.color.format)?;
        let device = self.device.clone();
        let slot = &mut self.slots[slot_index];
        if slot.depth.as_ref().map(|d| d.extent()) != Some(extent) {
            // The old depth image is retired, not destroyed: its last frame may still run.
            slot.depth = Some(Image::new(
                &device,
                ImageDesc::depth(extent.width, extent.height, DEPTH_FORMAT)
                    .name(format!("depth (slot {slot_index})")),
            )?);
        }
        slot.uniforms.write(0, bytemuck::bytes_of(&uniforms));
        let depth = slot.depth.as_ref().map(|d| (d.raw, d.view, full_range(&d.desc)));
        let Some((depth_image, depth_view, depth_range)) = depth else {
            unreachable!("depth image created above")
        };
        let cmd = slot.cmd;
        // SAFETY: the slot's previous submission retired (begin_frame), so its pool is idle.
        unsafe {
            device
                .raw
                .reset_command_pool(slot.pool, vk::CommandPoolResetFlags::empty())
                .map_err(VkError::call("vkResetCommandPool"))?;
            device
                .raw
                .begin_command_buffer(
                    cmd,
                    &vk::CommandBufferBeginInfo::default()
                        .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
                )
                .map_err(VkError::call("vkBeginCommandBuffer"))?;
        }
        device.begin_label(cmd, "forward");
        image_barrier_raw(
            &device,
            cmd,
            target.color.image,
            COLOR_RANGE,
            target.before,
            ImageAccess::ColorAttachment,
        );
        // Depth is cleared every frame, so its previous contents are discarded (UNDEFINED);
        // each slot has its own depth image, so no earlier frame can still be writing it.
        image_barrier_raw(
            &device,
            cmd,
            depth_image,
            depth_range,
            ImageAccess::Undefined,
            ImageAccess::DepthAttachment,
        );
        let bg = scene.background;
        let color_attachments = [vk::RenderingAttachmentInfo::default()
            .image_view(target.color.view)
            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .clear_value(vk::ClearValue { color: vk::ClearColorValue { float32: [bg.x, bg.y, bg.z, 1.0] } })];
        let depth_attachment = vk::RenderingAttachmentInfo::default()
            .image_view(depth_view)
            .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::DONT_CARE)
            // Reversed Z: the far plane is 0.
            .clear_value(vk::ClearValue {
                depth_stencil: vk::ClearDepthStencilValue { depth: 0.0, stencil: 0 },
            });
        let rendering = vk::RenderingInfo::default()
            .render_area(vk::Rect2D { offset: vk::Offset2D::default(), extent })
            .layer_count(1)
            .color_attachments(&color_attachments)
            .depth_attachment(&depth_attachment);
        // SAFETY: both attachments were transitioned above.
        unsafe { device.raw.cmd_begin_rendering(cmd, &rendering) };
        if let Some(gpu) = &self.scene {
            self.forward.record(cmd, pipeline, slot.frame_set, gpu, scene, extent);
        }
        unsafe { device.raw.cmd_end_rendering(cmd) };
        image_barrier_raw(
            &device,
            cmd,
            target.color.image,
            COLOR_RANGE,
            ImageAccess::ColorAttachment,
            target.after,
        );
        device.end_label(cmd);
        unsafe { device.raw.end_command_buffer(cmd) }.map_err(VkError::call("vkEndCommandBuffer"))?;

        let waits: Vec<_> = target
            .wait
            .iter()
            .map(|&s| {
                vk::SemaphoreSubmitInfo::default()
                    .semaphore(s)
                    .stage_mask(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT)
            })
            .collect();
        let signals: Vec<_> = target
            .signal
            .iter()
            .map(|&s| {
                vk::SemaphoreSubmitInfo::default()
                    .semaphore(s)
                    .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)
            })
            .collect();
        let value = device.submit(&[cmd], &waits, &signals, "forward")?;
        self.slots[slot_index].submitted = value;
        self.frame += 1;
        Ok(value)
    }
}

impl Drop for Renderer {
    fn drop(&mut self) {
        let _ = self.device.wait_idle();
        for slot in &self.slots {
            // SAFETY: the device is idle; command buffers are freed with their pools.
            unsafe { self.device.raw.destroy_command_pool(slot.pool, None) };
        }
    }
}

/// Transitions an image the renderer does not own (e.g. before a readback).
pub fn transition(
    device: &Device,
    cmd: vk::CommandBuffer,
    image: &Image,
    from: ImageAccess,
    to: ImageAccess,
) {
    image_barrier(device, cmd, image, from, to);
}
