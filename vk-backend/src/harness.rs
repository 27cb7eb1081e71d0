//! A compute-shader harness: runs a shader of the library once per grid point and reads its
//! results back, so the GLSL the passes include (brdf, shadow, packing) can be tested on the
//! device against hard cases and CPU references.
//!
//! The shader contract (see `shaders-glsl/brdf_test.comp`):
//! - `layout(local_size_x = 64) in;` ([`LOCAL_SIZE`]), and invocations past the count return;
//! - set 0, binding 0: `readonly buffer { vec4 inputs[]; }`, `inputs_per_invocation` vec4 each;
//! - set 0, binding 1: `writeonly buffer { vec4 outputs[]; }`, `outputs_per_invocation` each;
//! - push constant `uvec4 shape` = (invocations, inputs per invocation, outputs per invocation, 0).

use crate::context::Device;
use crate::error::VkResult;
use crate::pipelines::{DescriptorPool, DescriptorSetLayout, Pipeline, PipelineCache, PipelineLayout};
use crate::resources::{Buffer, BufferDesc, MemoryLocation};
use crate::shaders::ShaderLibrary;
use ash::vk;
use std::sync::Arc;

/// The workgroup size the harness dispatches for: the shader must declare `local_size_x = 64`.
pub const LOCAL_SIZE: u32 = 64;

/// Runs `shader` (a `.comp` of `shaders`) once per `inputs_per_invocation` vec4s of `inputs` and
/// returns `outputs_per_invocation` vec4s per invocation, in invocation order.
///
/// Outputs start as NaN, so a value the shader never writes fails any finiteness check instead
/// of reading as a plausible zero. Every object is named after `shader` and released when the
/// call returns. Panics when `inputs` is not a whole number of invocations, when either count
/// per invocation is 0, or when the grid exceeds one dispatch: those are caller bugs.
pub fn run_compute(
    device: &Arc<Device>,
    shaders: &ShaderLibrary,
    shader: &str,
    inputs: &[[f32; 4]],
    inputs_per_invocation: usize,
    outputs_per_invocation: usize,
) -> VkResult<Vec<[f32; 4]>> {
    run(device, shaders, shader, inputs, inputs_per_invocation, outputs_per_invocation, None)
}

/// [`run_compute`] for a shader that also samples a texture at set 0, binding 2 (`view` in
/// SHADER_READ_ONLY_OPTIMAL, readable by compute shaders, with `sampler`): the DFG table of
/// the furnace test, say.
pub fn run_compute_sampling(
    device: &Arc<Device>,
    shaders: &ShaderLibrary,
    shader: &str,
    inputs: &[[f32; 4]],
    inputs_per_invocation: usize,
    outputs_per_invocation: usize,
    texture: (vk::ImageView, vk::Sampler),
) -> VkResult<Vec<[f32; 4]>> {
    run(device, shaders, shader, inputs, inputs_per_invocation, outputs_per_invocation, Some(texture))
}

fn run(
    device: &Arc<Device>,
    shaders: &ShaderLibrary,
    shader: &str,
    inputs: &[[f32; 4]],
    inputs_per_invocation: usize,
    outputs_per_invocation: usize,
    texture: Option<(vk::ImageView, vk::Sampler)>,
) -> VkResult<Vec<[f32; 4]>> {
    assert!(inputs_per_invocation > 0 && outputs_per_invocation > 0, "empty invocation layout");
    assert!(
        inputs.len() % inputs_per_invocation == 0,
        "{} input vec4s are not a whole number of invocations of {inputs_per_invocation}",
        inputs.len()
    );
    let invocations = inputs.len() / inputs_per_invocation;
    if invocations == 0 {
        return Ok(Vec::new());
    }
    let groups = u32::try_from(invocations.div_ceil(LOCAL_SIZE as usize))
        .ok()
        .filter(|&g| g <= device.properties.limits.max_compute_work_group_count[0])
        .unwrap_or_else(|| panic!("{invocations} invocations do not fit one dispatch"));
    let vec4 = std::mem::size_of::<[f32; 4]>();

    let input_bytes: &[u8] = bytemuck::cast_slice(inputs);
    let mut input = Buffer::new(
        device,
        BufferDesc::upload(input_bytes.len() as u64, vk::BufferUsageFlags::STORAGE_BUFFER)
            .name(format!("{shader} inputs")),
    )?;
    input.write(0, input_bytes);
    let output_len = invocations * outputs_per_invocation;
    let output_size = (output_len * vec4) as u64;
    let mut output = Buffer::new(
        device,
        BufferDesc {
            size: output_size,
            usage: vk::BufferUsageFlags::STORAGE_BUFFER,
            location: MemoryLocation::GpuToCpu,
            name: format!("{shader} outputs"),
        },
    )?;
    output.write(0, bytemuck::cast_slice(&vec![[f32::NAN; 4]; output_len]));

    let mut bindings: Vec<_> = (0..2)
        .map(|binding| {
            vk::DescriptorSetLayoutBinding::default()
                .binding(binding)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::COMPUTE)
        })
        .collect();
    if texture.is_some() {
        bindings.push(
            vk::DescriptorSetLayoutBinding::default()
                .binding(2)
                .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::COMPUTE),
        );
    }
    let set_layout = DescriptorSetLayout::new(device, &bindings, &format!("{shader} set layout"))?;
    let pool = DescriptorPool::new(
        device,
        1,
        &[
            vk::DescriptorPoolSize { ty: vk::DescriptorType::STORAGE_BUFFER, descriptor_count: 2 },
            vk::DescriptorPoolSize { ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER, descriptor_count: 1 },
        ],
        &format!("{shader} descriptor pool"),
    )?;
    let set = pool.allocate(set_layout.raw, &format!("{shader} buffers"))?;
    let buffer_infos = [
        [vk::DescriptorBufferInfo { buffer: input.raw, offset: 0, range: vk::WHOLE_SIZE }],
        [vk::DescriptorBufferInfo { buffer: output.raw, offset: 0, range: vk::WHOLE_SIZE }],
    ];
    let image_info = texture.map(|(view, sampler)| {
        [vk::DescriptorImageInfo {
            sampler,
            image_view: view,
            image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
        }]
    });
    let mut writes: Vec<_> = buffer_infos
        .iter()
        .enumerate()
        .map(|(binding, info)| {
            vk::WriteDescriptorSet::default()
                .dst_set(set)
                .dst_binding(binding as u32)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .buffer_info(info)
        })
        .collect();
    if let Some(info) = image_info.as_ref() {
        writes.push(
            vk::WriteDescriptorSet::default()
                .dst_set(set)
                .dst_binding(2)
                .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                .image_info(info),
        );
    }
    // SAFETY: the set is not in use by any command buffer yet; both buffers are live.
    unsafe { device.raw.update_descriptor_sets(&writes, &[]) };

    let shape = [invocations as u32, inputs_per_invocation as u32, outputs_per_invocation as u32, 0];
    let push_range = vk::PushConstantRange::default()
        .stage_flags(vk::ShaderStageFlags::COMPUTE)
        .size(std::mem::size_of_val(&shape) as u32);
    let layout =
        PipelineLayout::new(device, &[set_layout.raw], &[push_range], &format!("{shader} pipeline layout"))?;
    let module = shaders.module(device, shader, &[])?;
    // An in-memory cache: a test harness should not touch the user's on-disk pipeline cache.
    let cache = PipelineCache::new(device, None)?;
    let pipeline = Pipeline::compute(device, &cache, &layout, module.raw, shader)?;
    drop(module);

    device.one_shot(shader, |cmd| {
        device.begin_label(cmd, shader);
        // SAFETY: `cmd` is recording; pipeline, layout and set are live and compatible, and
        // the push constants match the layout's single 16-byte range.
        unsafe {
            device.raw.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, pipeline.raw);
            device.raw.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::COMPUTE,
                layout.raw,
                0,
                &[set],
                &[],
            );
            device.raw.cmd_push_constants(
                cmd,
                layout.raw,
                vk::ShaderStageFlags::COMPUTE,
                0,
                bytemuck::cast_slice(&shape),
            );
            device.raw.cmd_dispatch(cmd, groups, 1, 1);
        }
        crate::sync::host_read_barrier(
            device,
            cmd,
            vk::PipelineStageFlags2::COMPUTE_SHADER,
            vk::AccessFlags2::SHADER_STORAGE_WRITE,
        );
        device.end_label(cmd);
    })?;

    // Readback memory is host-coherent on every device Coal runs on (as in crate::readback), so
    // no vkInvalidateMappedMemoryRanges is needed after the barrier and the wait.
    let mut results = vec![[0f32; 4]; output_len];
    bytemuck::cast_slice_mut(&mut results).copy_from_slice(&output.mapped()[..output_size as usize]);
    Ok(results)
}
