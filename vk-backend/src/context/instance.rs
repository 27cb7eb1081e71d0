//! The Vulkan instance: loader, optional Khronos validation with synchronization validation,
//! and the debug messenger.

use super::debug::{messenger_info, MessageLog};
use crate::error::{VkError, VkResult};
use ash::vk;
use std::ffi::{c_char, CStr};
use std::sync::Arc;

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// Whether to load the Khronos validation layer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Validation {
    /// No layer.
    Off,
    /// Load it when installed, otherwise warn and go on (the default of debug builds).
    IfAvailable,
    /// Load it or fail: tests, `--validate`, `COAL_VALIDATION=1`.
    Required,
}

impl Validation {
    /// The default for this build: `COAL_VALIDATION=1` requires it, `COAL_VALIDATION=0` turns it
    /// off, otherwise debug builds use it when available and release builds do not.
    pub fn from_env() -> Validation {
        match std::env::var("COAL_VALIDATION").as_deref() {
            Ok("1") | Ok("on") | Ok("true") => Validation::Required,
            Ok("0") | Ok("off") | Ok("false") => Validation::Off,
            _ if cfg!(debug_assertions) => Validation::IfAvailable,
            _ => Validation::Off,
        }
    }
}

/// What the instance is created with.
#[derive(Clone, Debug)]
pub struct InstanceDesc {
    /// Validation layer policy.
    pub validation: Validation,
    /// Surface extensions a window needs (from `ash_window::enumerate_required_extensions`).
    pub surface_extensions: Vec<&'static CStr>,
}

impl Default for InstanceDesc {
    fn default() -> Self {
        InstanceDesc { validation: Validation::from_env(), surface_extensions: Vec::new() }
    }
}

/// A Vulkan instance with its debug messenger. Destroyed when the last `Arc` goes.
pub struct Instance {
    /// The loader entry points.
    pub entry: ash::Entry,
    /// The ash instance.
    pub raw: ash::Instance,
    pub(crate) debug_utils: Option<ash::ext::debug_utils::Instance>,
    messenger: vk::DebugUtilsMessengerEXT,
    log: Arc<MessageLog>,
    validation: bool,
    surface_enabled: bool,
}

impl Instance {
    /// Creates the instance (Vulkan 1.3) with the layers and extensions `desc` asks for.
    pub fn new(desc: &InstanceDesc) -> VkResult<Arc<Instance>> {
        // SAFETY: loading the system Vulkan loader runs its initialisers; nothing else is shared.
        let entry = unsafe { ash::Entry::load() }.map_err(|e| VkError::Loading(e.to_string()))?;
        // SAFETY: plain enumeration calls on a freshly loaded entry.
        let layers = unsafe { entry.enumerate_instance_layer_properties() }
            .map_err(VkError::call("vkEnumerateInstanceLayerProperties"))?;
        let extensions = unsafe { entry.enumerate_instance_extension_properties(None) }
            .map_err(VkError::call("vkEnumerateInstanceExtensionProperties"))?;
        let has_layer = layers.iter().any(|l| l.layer_name_as_c_str().is_ok_and(|n| n == VALIDATION_LAYER));
        let has_ext =
            |name: &CStr| extensions.iter().any(|e| e.extension_name_as_c_str().is_ok_and(|n| n == name));

        let validation = match desc.validation {
            Validation::Off => false,
            Validation::IfAvailable if !has_layer => {
                tracing::warn!("VK_LAYER_KHRONOS_validation is not installed: running without validation");
                false
            }
            Validation::Required if !has_layer => {
                return Err(VkError::NoDevice(
                    "validation was required but VK_LAYER_KHRONOS_validation is not installed \
                     (apt-get install vulkan-validationlayers)"
                        .into(),
                ))
            }
            _ => true,
        };
        let debug_utils_available = has_ext(ash::ext::debug_utils::NAME) || validation;

        let mut ext_names: Vec<*const c_char> = Vec::new();
        if debug_utils_available {
            ext_names.push(ash::ext::debug_utils::NAME.as_ptr());
        }
        for ext in &desc.surface_extensions {
            if !has_ext(ext) {
                return Err(VkError::Surface(format!(
                    "the Vulkan loader lacks the instance extension {}",
                    ext.to_string_lossy()
                )));
            }
            ext_names.push(ext.as_ptr());
        }
        let layer_names: Vec<*const c_char> =
            if validation { vec![VALIDATION_LAYER.as_ptr()] } else { Vec::new() };

        let log = Arc::new(MessageLog::default());
        let app = vk::ApplicationInfo::default()
            .application_name(c"coal")
            .engine_name(c"coal")
            .api_version(vk::API_VERSION_1_3);
        let enabled_features = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut validation_features =
            vk::ValidationFeaturesEXT::default().enabled_validation_features(&enabled_features);
        // A messenger in the pNext chain also sees vkCreateInstance and vkDestroyInstance.
        let mut creation_messenger = messenger_info(Arc::as_ptr(&log));
        let mut info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_layer_names(&layer_names)
            .enabled_extension_names(&ext_names);
        if validation {
            info = info.push_next(&mut validation_features);
        }
        if debug_utils_available {
            info = info.push_next(&mut creation_messenger);
        }
        // SAFETY: every pointer in `info` refers to locals that outlive the call.
        let raw = unsafe { entry.create_instance(&info, None) }.map_err(VkError::call("vkCreateInstance"))?;

        let (debug_utils, messenger) = if debug_utils_available {
            let loader = ash::ext::debug_utils::Instance::new(&entry, &raw);
            let info = messenger_info(Arc::as_ptr(&log));
            // SAFETY: `log` outlives the messenger: it is destroyed in `Drop` before `log` is.
            let messenger = unsafe { loader.create_debug_utils_messenger(&info, None) }
                .map_err(VkError::call("vkCreateDebugUtilsMessengerEXT"))?;
            (Some(loader), messenger)
        } else {
            (None, vk::DebugUtilsMessengerEXT::null())
        };

        Ok(Arc::new(Instance {
            entry,
            raw,
            debug_utils,
            messenger,
            log,
            validation,
            surface_enabled: !desc.surface_extensions.is_empty(),
        }))
    }

    /// The log every validation message goes to.
    pub fn messages(&self) -> Arc<MessageLog> {
        self.log.clone()
    }

    /// Whether the validation layer is loaded.
    pub fn validation_enabled(&self) -> bool {
        self.validation
    }

    /// Whether the instance was created with surface extensions (can present to a window).
    pub fn surface_enabled(&self) -> bool {
        self.surface_enabled
    }

    /// Test-only: sends a performance warning through the loader to every messenger
    /// (`vkSubmitDebugUtilsMessageEXT`), the way the layer reports one, so a test can prove that
    /// a warning fails a run as an error does.
    #[cfg(feature = "test-hooks")]
    pub fn debug_submit_warning(&self) {
        let Some(loader) = &self.debug_utils else { return };
        let data = vk::DebugUtilsMessengerCallbackDataEXT::default()
            .message_id_name(c"COAL-TEST-INJECTED-WARNING")
            .message(c"test hook: an injected performance warning");
        // SAFETY: valid callback data with NUL-terminated strings that outlive the call.
        unsafe {
            loader.submit_debug_utils_message(
                vk::DebugUtilsMessageSeverityFlagsEXT::WARNING,
                vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
                &data,
            )
        };
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: the device (which holds an Arc to this instance) is gone, so nothing uses the
        // instance any more; the log outlives both destroy calls because it is a field of self.
        unsafe {
            if let Some(loader) = &self.debug_utils {
                loader.destroy_debug_utils_messenger(self.messenger, None);
            }
            self.raw.destroy_instance(None);
        }
    }
}
