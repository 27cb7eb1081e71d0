//! The logical device: physical-device selection, the graphics queue, memory, debug names,
//! timeline-tracked submission and deferred destruction.

use super::counts::LiveObjects;
use super::instance::Instance;
use super::retire::RetireQueue;
use crate::error::{VkError, VkResult};
use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};
use std::ffi::CString;
use std::mem::ManuallyDrop;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

type Retirement = Box<dyn FnOnce(&Device) + Send>;

/// A Vulkan device with its graphics queue and allocator. Destroyed when the last `Arc` goes:
/// resources hold an `Arc<Device>` so they can never outlive it.
pub struct Device {
    /// The instance this device belongs to.
    pub instance: Arc<Instance>,
    /// The chosen physical device.
    pub physical: vk::PhysicalDevice,
    /// The ash device.
    pub raw: ash::Device,
    /// Properties of the physical device (limits, name, timestamp period).
    pub properties: vk::PhysicalDeviceProperties,
    /// Queue family of [`Device::queue`]; graphics, compute and transfer capable.
    pub queue_family: u32,
    queue: Mutex<vk::Queue>,
    allocator: ManuallyDrop<Mutex<Allocator>>,
    debug_utils: Option<ash::ext::debug_utils::Device>,
    pub(crate) swapchain_fn: Option<ash::khr::swapchain::Device>,
    calibrated: Option<ash::ext::calibrated_timestamps::Device>,
    /// Signalled with value N when submission N has finished on the device.
    timeline: vk::Semaphore,
    submitted: AtomicU64,
    last_pass: Mutex<String>,
    retired: Mutex<RetireQueue<Retirement>>,
    one_shot_pool: Mutex<vk::CommandPool>,
    max_anisotropy: f32,
    live: LiveObjects,
    /// With the `COAL_TEST_SLOW_GPU` test hook: the latest value a wait returned for, which
    /// [`Device::completed`] reports instead of asking the driver.
    waited: Option<AtomicU64>,
}

/// How the physical device is chosen.
#[derive(Clone, Debug, Default)]
pub struct DeviceDesc {
    /// Pick the first device whose name contains this (case-insensitive); `COAL_DEVICE` by default.
    pub name_filter: Option<String>,
}

impl DeviceDesc {
    /// Reads `COAL_DEVICE`.
    pub fn from_env() -> DeviceDesc {
        DeviceDesc { name_filter: std::env::var("COAL_DEVICE").ok().filter(|s| !s.is_empty()) }
    }
}

fn type_rank(t: vk::PhysicalDeviceType) -> u32 {
    match t {
        vk::PhysicalDeviceType::DISCRETE_GPU => 0,
        vk::PhysicalDeviceType::INTEGRATED_GPU => 1,
        vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
        vk::PhysicalDeviceType::CPU => 3,
        _ => 4,
    }
}

impl Device {
    /// Selects a physical device (discrete, then integrated, then CPU; `desc.name_filter` first)
    /// and creates the logical device with the Vulkan 1.3 features Coal uses.
    pub fn new(instance: Arc<Instance>, desc: &DeviceDesc) -> VkResult<Arc<Device>> {
        let vki = &instance.raw;
        // SAFETY: enumeration on a live instance.
        let physicals = unsafe { vki.enumerate_physical_devices() }
            .map_err(VkError::call("vkEnumeratePhysicalDevices"))?;
        let mut candidates = Vec::new();
        let mut rejected = Vec::new();
        for pd in physicals {
            // SAFETY: `pd` comes from this instance.
            let props = unsafe { vki.get_physical_device_properties(pd) };
            let name =
                props.device_name_as_c_str().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            if let Some(filter) = &desc.name_filter {
                if !name.to_lowercase().contains(&filter.to_lowercase()) {
                    rejected.push(format!("{name}: does not match COAL_DEVICE={filter}"));
                    continue;
                }
            }
            match check_support(vki, pd, &props) {
                Ok(family) => candidates.push((type_rank(props.device_type), pd, props, family)),
                Err(why) => rejected.push(format!("{name}: {why}")),
            }
        }
        candidates.sort_by_key(|c| c.0);
        let Some((_, physical, properties, queue_family)) = candidates.into_iter().next() else {
            return Err(VkError::NoDevice(if rejected.is_empty() {
                "no Vulkan device found (is mesa-vulkan-drivers installed?)".into()
            } else {
                rejected.join("; ")
            }));
        };

        // SAFETY: `physical` is a valid handle of this instance.
        let supported = unsafe { vki.get_physical_device_features(physical) };
        let features = vk::PhysicalDeviceFeatures::default()
            .sampler_anisotropy(supported.sampler_anisotropy == vk::TRUE)
            .depth_clamp(supported.depth_clamp == vk::TRUE)
            .depth_bias_clamp(supported.depth_bias_clamp == vk::TRUE)
            .fill_mode_non_solid(supported.fill_mode_non_solid == vk::TRUE);
        let mut f12 = vk::PhysicalDeviceVulkan12Features::default().timeline_semaphore(true);
        let mut f13 =
            // maintenance4 is required by Vulkan 1.3; glslang's SPIR-V 1.6 compute shaders declare
            // their workgroup size with LocalSizeId, which needs it
            // (VUID-RuntimeSpirv-LocalSizeId-06434).
            vk::PhysicalDeviceVulkan13Features::default()
                .dynamic_rendering(true)
                .synchronization2(true)
                .maintenance4(true);
        let priorities = [1.0f32];
        let queue_infos = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(queue_family)
            .queue_priorities(&priorities)];
        let mut extensions = Vec::new();
        if instance.surface_enabled() {
            extensions.push(ash::khr::swapchain::NAME.as_ptr());
        }
        let calibration = supports_calibration(&instance, physical);
        if calibration {
            extensions.push(ash::ext::calibrated_timestamps::NAME.as_ptr());
        }
        let info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queue_infos)
            .enabled_extension_names(&extensions)
            .enabled_features(&features)
            .push_next(&mut f12)
            .push_next(&mut f13);
        // SAFETY: all pointers in `info` refer to locals alive for the call.
        let raw =
            unsafe { vki.create_device(physical, &info, None) }.map_err(VkError::call("vkCreateDevice"))?;
        // SAFETY: family and index 0 were requested above.
        let queue = unsafe { raw.get_device_queue(queue_family, 0) };

        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: vki.clone(),
            device: raw.clone(),
            physical_device: physical,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        })
        .map_err(|e| VkError::Allocation { name: "allocator".into(), message: e.to_string() })?;

        let mut timeline_info = vk::SemaphoreTypeCreateInfo::default()
            .semaphore_type(vk::SemaphoreType::TIMELINE)
            .initial_value(0);
        // SAFETY: plain object creation on the new device.
        let timeline = unsafe {
            raw.create_semaphore(&vk::SemaphoreCreateInfo::default().push_next(&mut timeline_info), None)
        }
        .map_err(VkError::call("vkCreateSemaphore"))?;
        let pool = unsafe {
            raw.create_command_pool(
                &vk::CommandPoolCreateInfo::default()
                    .queue_family_index(queue_family)
                    .flags(vk::CommandPoolCreateFlags::TRANSIENT),
                None,
            )
        }
        .map_err(VkError::call("vkCreateCommandPool"))?;

        let debug_utils =
            instance.debug_utils.as_ref().map(|_| ash::ext::debug_utils::Device::new(vki, &raw));
        let swapchain_fn = instance.surface_enabled().then(|| ash::khr::swapchain::Device::new(vki, &raw));
        let calibrated = calibration.then(|| ash::ext::calibrated_timestamps::Device::new(vki, &raw));
        let device = Arc::new(Device {
            instance,
            physical,
            raw,
            properties,
            queue_family,
            queue: Mutex::new(queue),
            allocator: ManuallyDrop::new(Mutex::new(allocator)),
            debug_utils,
            swapchain_fn,
            calibrated,
            timeline,
            submitted: AtomicU64::new(0),
            last_pass: Mutex::new(String::from("(none)")),
            retired: Mutex::new(RetireQueue::default()),
            one_shot_pool: Mutex::new(pool),
            max_anisotropy: max_anisotropy(&properties, supported.sampler_anisotropy == vk::TRUE),
            live: LiveObjects::default(),
            waited: crate::test_hooks::flag("COAL_TEST_SLOW_GPU").then(|| AtomicU64::new(0)),
        });
        device.set_name(device.timeline, "frame timeline");
        device.set_name(pool, "one-shot command pool");
        device.set_name(queue, "graphics queue");
        tracing::info!("Vulkan device: {}", device.name());
        Ok(device)
    }

    /// The device's name as the driver reports it.
    pub fn name(&self) -> String {
        self.properties.device_name_as_c_str().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default()
    }

    /// A device timestamp and `CLOCK_MONOTONIC` (ns) taken together, with the maximum deviation
    /// between them in ns, when the device has VK_EXT_calibrated_timestamps.
    pub fn calibrated_timestamps(&self) -> Option<(u64, u64, u64)> {
        let loader = self.calibrated.as_ref()?;
        let infos = [
            vk::CalibratedTimestampInfoEXT::default().time_domain(vk::TimeDomainEXT::DEVICE),
            vk::CalibratedTimestampInfoEXT::default().time_domain(vk::TimeDomainEXT::CLOCK_MONOTONIC),
        ];
        // SAFETY: both domains were reported by the device (see `supports_calibration`).
        let (stamps, deviation) = unsafe { loader.get_calibrated_timestamps(&infos) }.ok()?;
        Some((stamps[0], stamps[1], deviation))
    }

    /// The anisotropy material samplers use; 1 means off. See [`max_anisotropy`].
    pub fn max_anisotropy(&self) -> f32 {
        self.max_anisotropy
    }

    /// Gives `handle` a debug name that validation messages and capture tools show.
    pub fn set_name<H: vk::Handle>(&self, handle: H, name: &str) {
        let Some(utils) = &self.debug_utils else { return };
        let Ok(name) = CString::new(name) else { return };
        let info = vk::DebugUtilsObjectNameInfoEXT::default().object_handle(handle).object_name(&name);
        // SAFETY: `handle` is a live object of this device; naming failure only loses a label.
        let _ = unsafe { utils.set_debug_utils_object_name(&info) };
    }

    /// Opens a named region in a command buffer (shown by capture tools and in validation text).
    pub fn begin_label(&self, cmd: vk::CommandBuffer, name: &str) {
        let Some(utils) = &self.debug_utils else { return };
        let Ok(name) = CString::new(name) else { return };
        // SAFETY: `cmd` is in the recording state (caller's contract for any vkCmd*).
        unsafe {
            utils.cmd_begin_debug_utils_label(cmd, &vk::DebugUtilsLabelEXT::default().label_name(&name))
        };
    }

    /// Closes the region opened by [`Device::begin_label`].
    pub fn end_label(&self, cmd: vk::CommandBuffer) {
        if let Some(utils) = &self.debug_utils {
            // SAFETY: paired with a `begin_label` on the same recording command buffer.
            unsafe { utils.cmd_end_debug_utils_label(cmd) };
        }
    }

    /// The live-object counters (see [`Device::resource_counts`]).
    pub(crate) fn live(&self) -> &LiveObjects {
        &self.live
    }

    /// Destructions waiting for their submissions to finish.
    pub(crate) fn retired_len(&self) -> usize {
        self.retired.lock().map_or(0, |r| r.len())
    }

    /// Locks the allocator.
    pub(crate) fn allocator(&self) -> MutexGuard<'_, Allocator> {
        self.allocator.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Submits command buffers; the submission signals the timeline with the returned value.
    ///
    /// `pass` names the last pass in these command buffers, reported if the device is lost.
    pub fn submit(
        &self,
        command_buffers: &[vk::CommandBuffer],
        waits: &[vk::SemaphoreSubmitInfo<'_>],
        binary_signals: &[vk::SemaphoreSubmitInfo<'_>],
        pass: &str,
    ) -> VkResult<u64> {
        let queue = self.queue.lock().unwrap_or_else(|e| e.into_inner());
        let value = self.submitted.load(Ordering::Acquire) + 1;
        let cmds: Vec<_> = command_buffers
            .iter()
            .map(|&c| vk::CommandBufferSubmitInfo::default().command_buffer(c))
            .collect();
        let mut signals: Vec<_> = binary_signals.to_vec();
        signals.push(
            vk::SemaphoreSubmitInfo::default()
                .semaphore(self.timeline)
                .value(value)
                .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS),
        );
        let submit = vk::SubmitInfo2::default()
            .wait_semaphore_infos(waits)
            .command_buffer_infos(&cmds)
            .signal_semaphore_infos(&signals);
        if let Ok(mut last) = self.last_pass.lock() {
            pass.clone_into(&mut last);
        }
        // SAFETY: the queue is externally synchronised by the mutex held above; the command
        // buffers are executable (caller's contract).
        unsafe { self.raw.queue_submit2(*queue, &[submit], vk::Fence::null()) }
            .map_err(|e| self.map_lost(e, "vkQueueSubmit2"))?;
        self.submitted.store(value, Ordering::Release);
        Ok(value)
    }

    /// Runs `f` with the queue held (for libraries that submit on their own, such as a UI
    /// renderer's texture uploads); no other submission can run meanwhile.
    pub fn with_queue<R>(&self, f: impl FnOnce(vk::Queue) -> R) -> R {
        let queue = self.queue.lock().unwrap_or_else(|e| e.into_inner());
        f(*queue)
    }

    /// Presents through the queue (which presents as well as draws on every device Coal supports).
    pub(crate) fn present(&self, info: &vk::PresentInfoKHR<'_>) -> Result<bool, vk::Result> {
        let queue = self.queue.lock().unwrap_or_else(|e| e.into_inner());
        let Some(swapchain) = &self.swapchain_fn else {
            return Err(vk::Result::ERROR_EXTENSION_NOT_PRESENT);
        };
        // SAFETY: queue access is serialised by the mutex; `info` is valid for the call.
        unsafe { swapchain.queue_present(*queue, info) }
    }

    fn map_lost(&self, result: vk::Result, call: &'static str) -> VkError {
        if result == vk::Result::ERROR_DEVICE_LOST {
            VkError::DeviceLost { pass: self.last_pass.lock().map(|p| p.clone()).unwrap_or_default() }
        } else {
            VkError::Call { call, result }
        }
    }

    /// The value of the latest submission.
    pub fn submitted(&self) -> u64 {
        self.submitted.load(Ordering::Acquire)
    }

    /// The value of the latest submission the device has finished.
    pub fn completed(&self) -> VkResult<u64> {
        // The test hook's device looks as slow as a GPU behind the CPU: a submission is known
        // finished only once a wait has returned for it, to the program and to the validation
        // layer alike (which judges destructions by the submissions it has seen finish; lavapipe
        // finishes small frames before the next one begins).
        if let Some(waited) = &self.waited {
            return Ok(waited.load(Ordering::Acquire));
        }
        // SAFETY: the timeline semaphore lives as long as the device.
        unsafe { self.raw.get_semaphore_counter_value(self.timeline) }
            .map_err(|e| self.map_lost(e, "vkGetSemaphoreCounterValue"))
    }

    /// Blocks until submission `value` has finished, then frees what it retired.
    pub fn wait_for(&self, value: u64) -> VkResult<()> {
        let semaphores = [self.timeline];
        let values = [value];
        let info = vk::SemaphoreWaitInfo::default().semaphores(&semaphores).values(&values);
        // SAFETY: waiting on our own timeline semaphore.
        unsafe { self.raw.wait_semaphores(&info, u64::MAX) }
            .map_err(|e| self.map_lost(e, "vkWaitSemaphores"))?;
        if let Some(waited) = &self.waited {
            waited.fetch_max(value, Ordering::AcqRel);
        }
        self.collect_garbage()
    }

    /// Blocks until everything submitted has finished.
    pub fn wait_idle(&self) -> VkResult<()> {
        self.wait_for(self.submitted())?;
        // Presentation and one-shot submissions are not on the timeline: a device-wide wait
        // covers them too, so that what is destroyed next (swapchain semaphores) is idle for the
        // validation layer as well.
        let queue = self.queue.lock().unwrap_or_else(|e| e.into_inner());
        // SAFETY: the queue lock is held, so no other thread submits meanwhile.
        unsafe { self.raw.device_wait_idle() }.map_err(|e| self.map_lost(e, "vkDeviceWaitIdle"))?;
        drop(queue);
        self.collect_garbage()
    }

    /// Defers destroying something the device may still be using: `destroy` runs once the
    /// device has finished every submission made so far (polled at each frame's start by
    /// [`Device::wait_for`], and run at the latest when the device drops).
    ///
    /// Call it only after the last submission that records the object has been made (drop an
    /// object between frames, never between recording it and submitting that recording): the
    /// key is the latest submitted value, see `context/retire.rs`.
    pub fn retire(&self, destroy: impl FnOnce(&Device) + Send + 'static) {
        let after = self.submitted();
        if let Ok(mut retired) = self.retired.lock() {
            retired.push(after, Box::new(destroy));
        }
    }

    /// Runs the destructions whose submissions have finished.
    pub fn collect_garbage(&self) -> VkResult<()> {
        let completed = self.completed()?;
        let ready = match self.retired.lock() {
            Ok(mut retired) => retired.take_ready(completed),
            Err(_) => return Ok(()),
        };
        for destroy in ready {
            destroy(self);
        }
        Ok(())
    }

    /// Records `record` into a fresh command buffer, submits it and waits for it (uploads, layout
    /// set-up). Not for per-frame work.
    pub fn one_shot(&self, name: &str, record: impl FnOnce(vk::CommandBuffer)) -> VkResult<()> {
        let pool = self.one_shot_pool.lock().unwrap_or_else(|e| e.into_inner());
        let info = vk::CommandBufferAllocateInfo::default()
            .command_pool(*pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool is externally synchronised by the mutex held for this whole function.
        let cmd = unsafe { self.raw.allocate_command_buffers(&info) }
            .map_err(VkError::call("vkAllocateCommandBuffers"))?[0];
        self.set_name(cmd, name);
        let result = (|| {
            unsafe {
                self.raw.begin_command_buffer(
                    cmd,
                    &vk::CommandBufferBeginInfo::default()
                        .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
                )
            }
            .map_err(VkError::call("vkBeginCommandBuffer"))?;
            record(cmd);
            unsafe { self.raw.end_command_buffer(cmd) }.map_err(VkError::call("vkEndCommandBuffer"))?;
            let value = self.submit(&[cmd], &[], &[], name)?;
            self.wait_for(value)
        })();
        // SAFETY: the buffer has finished executing (waited above) or was never submitted.
        unsafe { self.raw.free_command_buffers(*pool, &[cmd]) };
        result
    }

    /// Test-only: makes an invalid API call so a test can prove the messenger catches violations.
    ///
    /// Creates a sampler whose `maxAnisotropy` exceeds the device limit (or, on a device without
    /// `samplerAnisotropy`, enables anisotropy at all): drivers accept it, the layer must report
    /// VUID-VkSamplerCreateInfo-anisotropyEnable-01071 (or -01070).
    #[cfg(feature = "test-hooks")]
    pub fn debug_make_invalid_call(&self) {
        let info = vk::SamplerCreateInfo::default()
            .anisotropy_enable(true)
            .max_anisotropy(self.properties.limits.max_sampler_anisotropy * 4.0 + 64.0)
            .max_lod(vk::LOD_CLAMP_NONE);
        // SAFETY: deliberately invalid parameters, valid pointers; the sampler is destroyed at once.
        if let Ok(sampler) = unsafe { self.raw.create_sampler(&info, None) } {
            unsafe { self.raw.destroy_sampler(sampler, None) };
        }
    }

    /// Test-only: creates a buffer, an image (neither bound to memory) and a descriptor set with
    /// its layout and pool, and forgets them, so a test can prove that leaks fail the suite.
    #[cfg(feature = "test-hooks")]
    pub fn debug_leak_objects(&self) {
        let buffer = vk::BufferCreateInfo::default().size(256).usage(vk::BufferUsageFlags::UNIFORM_BUFFER);
        let image = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(vk::Format::R8G8B8A8_UNORM)
            .extent(vk::Extent3D { width: 4, height: 4, depth: 1 })
            .mip_levels(1)
            .array_layers(1)
            .samples(vk::SampleCountFlags::TYPE_1)
            .usage(vk::ImageUsageFlags::SAMPLED);
        let binding = [vk::DescriptorSetLayoutBinding::default()
            .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
            .descriptor_count(1)
            .stage_flags(vk::ShaderStageFlags::FRAGMENT)];
        let sizes = [vk::DescriptorPoolSize { ty: vk::DescriptorType::UNIFORM_BUFFER, descriptor_count: 1 }];
        // SAFETY: valid create infos; the objects are deliberately never destroyed.
        unsafe {
            let _ = self.raw.create_buffer(&buffer, None);
            let _ = self.raw.create_image(&image, None);
            let layout = self.raw.create_descriptor_set_layout(
                &vk::DescriptorSetLayoutCreateInfo::default().bindings(&binding),
                None,
            );
            let pool = self.raw.create_descriptor_pool(
                &vk::DescriptorPoolCreateInfo::default().max_sets(1).pool_sizes(&sizes),
                None,
            );
            if let (Ok(layout), Ok(pool)) = (layout, pool) {
                let layouts = [layout];
                let _ = self.raw.allocate_descriptor_sets(
                    &vk::DescriptorSetAllocateInfo::default().descriptor_pool(pool).set_layouts(&layouts),
                );
            }
        }
    }
}

/// The anisotropy for material textures: `COAL_ANISOTROPY` (1 to the device limit) if set, else
/// 8 on GPUs and 1 (off) on CPU devices. lavapipe supports anisotropic filtering but pays for
/// it dearly: the demo scene at 256x256 takes about 160 ms a frame with 8x and 4 ms without
/// (release build, `coal render --frames 11` against `--frames 1`).
fn max_anisotropy(props: &vk::PhysicalDeviceProperties, supported: bool) -> f32 {
    if !supported {
        return 1.0;
    }
    let limit = props.limits.max_sampler_anisotropy.max(1.0);
    let requested = std::env::var("COAL_ANISOTROPY").ok().and_then(|v| v.parse::<f32>().ok());
    match requested {
        Some(v) if v.is_finite() => v.clamp(1.0, limit),
        _ if props.device_type == vk::PhysicalDeviceType::CPU => 1.0,
        _ => limit.min(8.0),
    }
}

/// Whether the device offers VK_EXT_calibrated_timestamps with both the device and the
/// CLOCK_MONOTONIC time domains (so GPU spans can be placed exactly on the CPU's clock).
fn supports_calibration(instance: &Instance, physical: vk::PhysicalDevice) -> bool {
    // SAFETY: enumeration on a valid physical device of this instance.
    let extensions =
        unsafe { instance.raw.enumerate_device_extension_properties(physical) }.unwrap_or_default();
    let has = extensions
        .iter()
        .any(|e| e.extension_name_as_c_str().is_ok_and(|n| n == ash::ext::calibrated_timestamps::NAME));
    if !has || !cfg!(target_os = "linux") {
        return false;
    }
    let loader = ash::ext::calibrated_timestamps::Instance::new(&instance.entry, &instance.raw);
    // SAFETY: as above.
    let domains =
        unsafe { loader.get_physical_device_calibrateable_time_domains(physical) }.unwrap_or_default();
    domains.contains(&vk::TimeDomainEXT::DEVICE) && domains.contains(&vk::TimeDomainEXT::CLOCK_MONOTONIC)
}

/// Checks Vulkan 1.3 with the needed features and finds a graphics+compute queue family.
fn check_support(
    vki: &ash::Instance,
    pd: vk::PhysicalDevice,
    props: &vk::PhysicalDeviceProperties,
) -> Result<u32, String> {
    if props.api_version < vk::API_VERSION_1_3 {
        return Err(format!(
            "Vulkan {}.{} < 1.3",
            vk::api_version_major(props.api_version),
            vk::api_version_minor(props.api_version)
        ));
    }
    let mut f12 = vk::PhysicalDeviceVulkan12Features::default();
    let mut f13 = vk::PhysicalDeviceVulkan13Features::default();
    let mut features = vk::PhysicalDeviceFeatures2::default().push_next(&mut f12).push_next(&mut f13);
    // SAFETY: querying a valid physical device into a properly chained struct.
    unsafe { vki.get_physical_device_features2(pd, &mut features) };
    if f13.dynamic_rendering != vk::TRUE
        || f13.synchronization2 != vk::TRUE
        || f13.maintenance4 != vk::TRUE
        || f12.timeline_semaphore != vk::TRUE
    {
        return Err("lacks dynamicRendering, synchronization2, maintenance4 or timelineSemaphore".into());
    }
    // SAFETY: as above.
    let families = unsafe { vki.get_physical_device_queue_family_properties(pd) };
    families
        .iter()
        .position(|f| f.queue_flags.contains(vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE))
        .map(|i| i as u32)
        .ok_or_else(|| "no graphics+compute queue".into())
}

impl Drop for Device {
    fn drop(&mut self) {
        if let Err(e) = self.wait_idle() {
            tracing::error!("waiting for the device at shutdown: {e}");
        }
        // Everything still retired must go now, before the allocator and the device.
        let rest = self.retired.lock().map(|mut r| r.take_all()).unwrap_or_default();
        for destroy in rest {
            destroy(self);
        }
        // SAFETY: the device is idle, every resource holding an Arc<Device> is gone (we are in
        // its Drop), and the allocator is dropped exactly once, here, before the device.
        unsafe {
            let pool = *self.one_shot_pool.get_mut().unwrap_or_else(|e| e.into_inner());
            self.raw.destroy_command_pool(pool, None);
            self.raw.destroy_semaphore(self.timeline, None);
            ManuallyDrop::drop(&mut self.allocator);
            self.raw.destroy_device(None);
        }
    }
}
