//! A window surface and its swapchain: resize, minimise (zero extent), out-of-date and
//! suboptimal handling, vsync on or off.
//!
//! Lifetimes: an acquire semaphore per frame slot (reused once the slot's previous frame
//! retired); a present semaphore per swapchain image (reused when that image comes back from
//! the presentation engine); a rebuild hands the old swapchain, its views and its present
//! semaphores to [`RetiredSwapchains`], and waits for nothing.

use super::retired::{OldSwapchain, RetiredSwapchains, MAX_PENDING};
use super::ColorTarget;
use crate::context::{Device, Instance};
use crate::error::{VkError, VkResult};
use ash::vk;
use raw_window_handle::{RawDisplayHandle, RawWindowHandle};
use std::ffi::CStr;
use std::sync::Arc;

/// A `VkSurfaceKHR` for one window.
pub struct Surface {
    /// The Vulkan handle.
    pub raw: vk::SurfaceKHR,
    loader: ash::khr::surface::Instance,
    instance: Arc<Instance>,
}

impl Surface {
    /// The instance extensions a surface on this display needs.
    pub fn required_extensions(display: RawDisplayHandle) -> VkResult<Vec<&'static CStr>> {
        let names = ash_window::enumerate_required_extensions(display)
            .map_err(|e| VkError::Surface(format!("unsupported window system: {e}")))?;
        // SAFETY: ash-window returns pointers to static NUL-terminated extension names.
        Ok(names.iter().map(|&p| unsafe { CStr::from_ptr(p) }).collect())
    }

    /// Creates a surface for a window.
    ///
    /// # Safety
    /// The window behind the handles must outlive the surface.
    pub unsafe fn new(
        instance: &Arc<Instance>,
        display: RawDisplayHandle,
        window: RawWindowHandle,
    ) -> VkResult<Surface> {
        // SAFETY: the caller guarantees the handles stay valid; the instance has the surface
        // extensions (checked by `Instance::new`).
        let raw =
            unsafe { ash_window::create_surface(&instance.entry, &instance.raw, display, window, None) }
                .map_err(|e| VkError::Surface(e.to_string()))?;
        Ok(Surface {
            raw,
            loader: ash::khr::surface::Instance::new(&instance.entry, &instance.raw),
            instance: instance.clone(),
        })
    }
}

impl Drop for Surface {
    fn drop(&mut self) {
        // SAFETY: the swapchain that used it has been destroyed (it holds an Arc to nothing
        // here, but `Swapchain` owns the surface and drops it last).
        unsafe { self.loader.destroy_surface(self.raw, None) };
        let _ = &self.instance;
    }
}

/// What the swapchain should look like.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SwapchainDesc {
    /// The window's size in pixels (the surface's own extent wins where it has one).
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// FIFO when on; mailbox, then immediate, when off.
    pub vsync: bool,
}

/// A swapchain image acquired for one frame.
#[derive(Clone, Copy, Debug)]
pub struct AcquiredImage {
    /// Index to present.
    pub index: u32,
    /// The image as a render target.
    pub target: ColorTarget,
    /// Signalled when the image may be written: the frame's submission waits on it.
    pub acquired: vk::Semaphore,
    /// The frame's submission signals it; presentation waits on it. It belongs to the image:
    /// signal it only in the submission that waits on `acquired`, which orders the signal
    /// after the presentation engine has finished the image's previous present (and its wait
    /// on this same semaphore).
    pub rendered: vk::Semaphore,
}

/// A swapchain over a surface. Recreated on resize and when out of date or suboptimal; a zero
/// extent (a minimised window) hands out no images until the window is restored, and the
/// swapchain is kept meanwhile, to be rebuilt from on restore.
pub struct Swapchain {
    device: Arc<Device>,
    surface: Surface,
    raw: vk::SwapchainKHR,
    images: Vec<vk::Image>,
    views: Vec<vk::ImageView>,
    /// One "rendered" semaphore per image: presentation of image i may still be waiting on it
    /// when another image is acquired, so they cannot be shared per frame slot.
    rendered: Vec<vk::Semaphore>,
    /// One "acquired" semaphore per frame slot, reused when that slot's previous frame retired.
    acquired: Vec<vk::Semaphore>,
    format: vk::SurfaceFormatKHR,
    extent: vk::Extent2D,
    desc: SwapchainDesc,
    stale: bool,
    created: bool,
    recreations: u32,
    surface_reports: u32,
    retired: RetiredSwapchains,
}

impl Swapchain {
    /// Creates the swapchain; `frame_slots` is the number of frames in flight.
    pub fn new(
        device: &Arc<Device>,
        surface: Surface,
        desc: SwapchainDesc,
        frame_slots: usize,
    ) -> VkResult<Swapchain> {
        // SAFETY: surface and physical device belong to the same instance.
        let supported = unsafe {
            surface.loader.get_physical_device_surface_support(
                device.physical,
                device.queue_family,
                surface.raw,
            )
        }
        .map_err(VkError::call("vkGetPhysicalDeviceSurfaceSupportKHR"))?;
        if !supported {
            return Err(VkError::Surface("the graphics queue cannot present to this window".into()));
        }
        let formats =
            unsafe { surface.loader.get_physical_device_surface_formats(device.physical, surface.raw) }
                .map_err(VkError::call("vkGetPhysicalDeviceSurfaceFormatsKHR"))?;
        // The passes write linear colour: an sRGB swapchain encodes it for free.
        let format = formats
            .iter()
            .copied()
            .find(|f| {
                matches!(f.format, vk::Format::B8G8R8A8_SRGB | vk::Format::R8G8B8A8_SRGB)
                    && f.color_space == vk::ColorSpaceKHR::SRGB_NONLINEAR
            })
            .or_else(|| formats.first().copied())
            .ok_or_else(|| VkError::Surface("the surface offers no formats".into()))?;
        let mut acquired = Vec::with_capacity(frame_slots);
        for i in 0..frame_slots {
            let semaphore = create_semaphore(device)?;
            device.set_name(semaphore, &format!("swapchain acquired (slot {i})"));
            acquired.push(semaphore);
        }
        let mut swapchain = Swapchain {
            device: device.clone(),
            surface,
            raw: vk::SwapchainKHR::null(),
            images: Vec::new(),
            views: Vec::new(),
            rendered: Vec::new(),
            acquired,
            format,
            extent: vk::Extent2D::default(),
            desc,
            stale: true,
            created: false,
            recreations: 0,
            surface_reports: 0,
            retired: RetiredSwapchains::default(),
        };
        swapchain.rebuild()?;
        Ok(swapchain)
    }

    /// The colour format of the images.
    pub fn format(&self) -> vk::Format {
        self.format.format
    }

    /// The current extent (zero while minimised).
    pub fn extent(&self) -> vk::Extent2D {
        self.extent
    }

    /// How many times the swapchain was rebuilt after creation.
    pub fn recreations(&self) -> u32 {
        self.recreations
    }

    /// How many times acquire or present reported the swapchain out of date or suboptimal
    /// (the surface changed without a [`Swapchain::resize`] saying so first).
    pub fn surface_reports(&self) -> u32 {
        self.surface_reports
    }

    /// Asks for a new size (a window resize); rebuilt before the next acquire.
    pub fn resize(&mut self, width: u32, height: u32) {
        if (width, height) != (self.desc.width, self.desc.height) {
            self.desc.width = width;
            self.desc.height = height;
            self.stale = true;
        }
    }

    /// Waits, for at most `timeout`, until the surface reports a `width` x `height` extent (a
    /// window resize the window system applies on its own time); whether it did. A surface that
    /// takes the swapchain's size (Wayland) reports none: false at once.
    pub fn wait_for_surface_size(
        &self,
        width: u32,
        height: u32,
        timeout: std::time::Duration,
    ) -> VkResult<bool> {
        let start = std::time::Instant::now();
        loop {
            let extent = self.surface_capabilities()?.current_extent;
            if (extent.width, extent.height) == (width, height) {
                return Ok(true);
            }
            if extent.width == u32::MAX || start.elapsed() >= timeout {
                return Ok(false);
            }
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
    }

    fn surface_capabilities(&self) -> VkResult<vk::SurfaceCapabilitiesKHR> {
        // SAFETY: surface and physical device belong to the same instance.
        unsafe {
            self.surface
                .loader
                .get_physical_device_surface_capabilities(self.device.physical, self.surface.raw)
        }
        .map_err(VkError::call("vkGetPhysicalDeviceSurfaceCapabilitiesKHR"))
    }

    /// Switches vsync; rebuilt before the next acquire.
    pub fn set_vsync(&mut self, vsync: bool) {
        if vsync != self.desc.vsync {
            self.desc.vsync = vsync;
            self.stale = true;
        }
    }

    /// Acquires the next image for frame slot `slot`. `Ok(None)`: nothing to draw this frame
    /// (minimised, or the swapchain went out of date and is rebuilt next time).
    ///
    /// The caller must have waited for the previous frame of `slot` to retire.
    pub fn acquire(&mut self, slot: usize) -> VkResult<Option<AcquiredImage>> {
        if self.stale {
            self.rebuild()?;
        }
        if self.raw == vk::SwapchainKHR::null() || self.extent.width == 0 {
            return Ok(None);
        }
        let acquired = self.acquired[slot % self.acquired.len()];
        let loader = self.swapchain_fn();
        // SAFETY: the semaphore is unsignalled: its last wait (slot's previous frame) retired.
        let result = unsafe { loader.acquire_next_image(self.raw, u64::MAX, acquired, vk::Fence::null()) };
        let index = match result {
            // Suboptimal still acquired an image and signals the semaphore: draw this frame,
            // rebuild before the next one.
            Ok((index, suboptimal)) => {
                if suboptimal {
                    self.note_surface_report("acquire", vk::Result::SUBOPTIMAL_KHR);
                }
                index
            }
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => {
                self.note_surface_report("acquire", vk::Result::ERROR_OUT_OF_DATE_KHR);
                return Ok(None);
            }
            Err(e) => return Err(VkError::Call { call: "vkAcquireNextImageKHR", result: e }),
        };
        let i = index as usize;
        Ok(Some(AcquiredImage {
            index,
            target: ColorTarget {
                image: self.images[i],
                view: self.views[i],
                format: self.format.format,
                extent: self.extent,
            },
            acquired,
            rendered: self.rendered[i],
        }))
    }

    /// Presents an image acquired by [`Swapchain::acquire`] once its `rendered` semaphore fires.
    /// Call it after the submission that signals `rendered`.
    pub fn present(&mut self, image: &AcquiredImage) -> VkResult<()> {
        let swapchains = [self.raw];
        let indices = [image.index];
        let waits = [image.rendered];
        let info = vk::PresentInfoKHR::default()
            .wait_semaphores(&waits)
            .swapchains(&swapchains)
            .image_indices(&indices);
        // An out-of-date present still enqueues its semaphore wait (vkQueuePresentKHR's
        // description says so), so it counts as a present below.
        match self.device.present(&info) {
            Ok(false) => {}
            Ok(true) => self.note_surface_report("present", vk::Result::SUBOPTIMAL_KHR),
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => {
                self.note_surface_report("present", vk::Result::ERROR_OUT_OF_DATE_KHR)
            }
            Err(e) => return Err(VkError::Call { call: "vkQueuePresentKHR", result: e }),
        }
        let proven = self.retired.presented(image.index);
        if !proven.is_empty() {
            tracing::debug!("{} retired swapchains proven done with presentation", proven.len());
            // Keyed to the latest submission, which is at least the one that waited on this
            // image's acquire: see `retired.rs`.
            self.device.retire(move |device| proven.into_iter().for_each(|old| old.destroy(device)));
        }
        Ok(())
    }

    /// The surface changed under the swapchain: rebuilt before the next acquire.
    fn note_surface_report(&mut self, call: &str, result: vk::Result) {
        tracing::debug!("swapchain {call}: {result:?}");
        self.stale = true;
        self.surface_reports += 1;
    }

    fn swapchain_fn(&self) -> &ash::khr::swapchain::Device {
        self.device.swapchain_fn.as_ref().expect("a swapchain needs a device created with surface extensions")
    }

    /// Rebuilds for the current surface extent. Nothing is waited for: what the old swapchain
    /// used goes to [`RetiredSwapchains`], except when [`MAX_PENDING`] of them are waiting
    /// already (a resize on every frame), where the device is waited for once.
    fn rebuild(&mut self) -> VkResult<()> {
        let caps = self.surface_capabilities()?;
        // u32::MAX means the surface takes the size of the swapchain.
        let extent = if caps.current_extent.width != u32::MAX {
            caps.current_extent
        } else {
            vk::Extent2D {
                width: self.desc.width.clamp(caps.min_image_extent.width, caps.max_image_extent.width),
                height: self.desc.height.clamp(caps.min_image_extent.height, caps.max_image_extent.height),
            }
        };
        // A window reported at 0x0 (minimised) has nothing to present to, whatever the surface
        // still says about its last size. The swapchain stays (no image is acquired from it
        // meanwhile) and the restore is rebuilt from it.
        if extent.width == 0 || extent.height == 0 || self.desc.width == 0 || self.desc.height == 0 {
            self.extent = vk::Extent2D::default();
            // Stay stale: poll the surface again on every acquire until it has an area.
            self.stale = true;
            return Ok(());
        }
        let modes = unsafe {
            self.surface
                .loader
                .get_physical_device_surface_present_modes(self.device.physical, self.surface.raw)
        }
        .map_err(VkError::call("vkGetPhysicalDeviceSurfacePresentModesKHR"))?;
        let present_mode = if self.desc.vsync {
            vk::PresentModeKHR::FIFO
        } else {
            [vk::PresentModeKHR::MAILBOX, vk::PresentModeKHR::IMMEDIATE]
                .into_iter()
                .find(|m| modes.contains(m))
                .unwrap_or(vk::PresentModeKHR::FIFO)
        };
        let old = self.raw;
        let mut image_count = caps.min_image_count + 1;
        if caps.max_image_count > 0 {
            image_count = image_count.min(caps.max_image_count);
        }
        let info = vk::SwapchainCreateInfoKHR::default()
            .surface(self.surface.raw)
            .min_image_count(image_count)
            .image_format(self.format.format)
            .image_color_space(self.format.color_space)
            .image_extent(extent)
            .image_array_layers(1)
            .image_usage(vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC)
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(caps.current_transform)
            .composite_alpha(vk::CompositeAlphaFlagsKHR::OPAQUE)
            .present_mode(present_mode)
            .clipped(true)
            .old_swapchain(old);
        let loader = self.swapchain_fn().clone();
        // SAFETY: valid create info; `old` is the current, non-retired swapchain of this surface.
        let created = unsafe { loader.create_swapchain(&info, None) };
        // `old` is retired by the call whether or not it succeeded: no image is acquired from
        // it again, and what it used waits for its presents.
        self.raw = vk::SwapchainKHR::null();
        if old != vk::SwapchainKHR::null() {
            let views = std::mem::take(&mut self.views);
            let rendered = std::mem::take(&mut self.rendered);
            self.images.clear();
            self.retired.retire(OldSwapchain { raw: old, views, rendered });
            if self.retired.len() > MAX_PENDING {
                // No presentation feedback will come in time (see `MAX_PENDING`): an idle queue
                // has executed every present's semaphore wait.
                tracing::debug!("{} retired swapchains unproven: waiting for the device", self.retired.len());
                self.device.wait_idle()?;
                self.retired.destroy_all(&self.device);
            }
        }
        self.raw = created.map_err(VkError::call("vkCreateSwapchainKHR"))?;
        self.device.set_name(self.raw, "swapchain");
        self.images = unsafe { loader.get_swapchain_images(self.raw) }
            .map_err(VkError::call("vkGetSwapchainImagesKHR"))?;
        for (i, &image) in self.images.iter().enumerate() {
            self.device.set_name(image, &format!("swapchain image {i}"));
            let view_info = vk::ImageViewCreateInfo::default()
                .image(image)
                .view_type(vk::ImageViewType::TYPE_2D)
                .format(self.format.format)
                .subresource_range(super::COLOR_RANGE);
            let view = unsafe { self.device.raw.create_image_view(&view_info, None) }
                .map_err(VkError::call("vkCreateImageView"))?;
            self.device.set_name(view, &format!("swapchain image {i} view"));
            self.views.push(view);
            let semaphore = create_semaphore(&self.device)?;
            self.device.set_name(semaphore, &format!("swapchain rendered (image {i})"));
            self.rendered.push(semaphore);
        }
        if self.created {
            self.recreations += 1;
        }
        self.created = true;
        self.extent = extent;
        self.stale = false;
        tracing::debug!(
            "swapchain {}x{} {:?} {:?}",
            extent.width,
            extent.height,
            self.format.format,
            present_mode
        );
        Ok(())
    }
}

fn create_semaphore(device: &Device) -> VkResult<vk::Semaphore> {
    // SAFETY: plain object creation.
    unsafe { device.raw.create_semaphore(&vk::SemaphoreCreateInfo::default(), None) }
        .map_err(VkError::call("vkCreateSemaphore"))
}

impl Drop for Swapchain {
    fn drop(&mut self) {
        // No present comes after the last one to prove it processed: an idle queue is the
        // bound left. The wait also runs the retirements of proven old swapchains, which must
        // go before the surface (dropped after this).
        let _ = self.device.wait_idle();
        if self.raw != vk::SwapchainKHR::null() {
            let views = std::mem::take(&mut self.views);
            let rendered = std::mem::take(&mut self.rendered);
            OldSwapchain { raw: self.raw, views, rendered }.destroy(&self.device);
        }
        self.retired.destroy_all(&self.device);
        // SAFETY: idle device; the acquire semaphores have no pending operations.
        for semaphore in self.acquired.drain(..) {
            unsafe { self.device.raw.destroy_semaphore(semaphore, None) };
        }
    }
}

/// A device that can present to one window: the device, the window's surface, and the
/// validation messages of its instance.
pub struct WindowDevice {
    /// The device (its instance has the window system's surface extensions).
    pub device: Arc<Device>,
    /// The window's surface.
    pub surface: Surface,
    /// The instance's validation messages.
    pub messages: Arc<crate::context::MessageLog>,
}

/// Creates an instance with the surface extensions `window`'s display needs, a surface for
/// `window`, and a device (`COAL_DEVICE` picks it by name).
///
/// # Safety
/// The window must outlive the returned surface (drop the swapchain and surface first).
pub unsafe fn create_window_device(
    window: &(impl raw_window_handle::HasDisplayHandle + raw_window_handle::HasWindowHandle),
    validation: crate::context::Validation,
) -> VkResult<WindowDevice> {
    let display = window.display_handle().map_err(|e| VkError::Surface(e.to_string()))?.as_raw();
    let window = window.window_handle().map_err(|e| VkError::Surface(e.to_string()))?.as_raw();
    let instance = crate::context::Instance::new(&crate::context::InstanceDesc {
        validation,
        surface_extensions: Surface::required_extensions(display)?,
    })?;
    let messages = instance.messages();
    // SAFETY: forwarded to the caller.
    let surface = unsafe { Surface::new(&instance, display, window)? };
    let device = Device::new(instance, &crate::context::DeviceDesc::from_env())?;
    // Lets the window programs' tests prove a layer error reaches their exit status.
    #[cfg(feature = "test-hooks")]
    if std::env::var_os("COAL_TEST_INVALID_CALL").is_some() {
        device.debug_make_invalid_call();
    }
    Ok(WindowDevice { device, surface, messages })
}
