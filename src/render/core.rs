//! The first layer: the Vulkan loader, the instance and, with `--validate`, the Khronos
//! validation layer with a debug messenger (spec §9). Every validation message goes to stderr
//! with its id; an ERROR is remembered so the program can exit with status 3.

use std::borrow::Cow;
use std::ffi::{c_char, c_void, CStr};
use std::sync::atomic::{AtomicBool, Ordering};

use ash::vk;

use super::NO_DEVICE;
use crate::error::{Error, Result};

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// Set by the messenger when the validation layer reports an ERROR; the callback has no other
/// channel back to the program, and the flag must survive the instance (teardown messages).
static VALIDATION_ERROR: AtomicBool = AtomicBool::new(false);

/// Whether the validation layer has reported an error since the program started.
pub fn validation_error_reported() -> bool {
    VALIDATION_ERROR.load(Ordering::SeqCst)
}

/// Entry, instance and the optional messenger, dropped in that reverse order: the messenger,
/// then the instance, then the loader. Shared (`Arc`) by the device and the window surface,
/// so it goes after every object made from the instance.
pub struct Core {
    _messenger: Option<Messenger>,
    instance: Instance,
    pub entry: ash::Entry,
}

/// The instance, destroyed when it drops.
struct Instance(ash::Instance);

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: every object made from the instance is gone: they are held by owners that
        // hold the `Core` (through an `Arc`), and the messenger is declared before it.
        unsafe { self.0.destroy_instance(None) }
    }
}

/// The debug messenger of `--validate`, destroyed when it drops.
struct Messenger {
    loader: ash::ext::debug_utils::Instance,
    handle: vk::DebugUtilsMessengerEXT,
}

impl Drop for Messenger {
    fn drop(&mut self) {
        // SAFETY: plain Vulkan call; the instance is dropped after the messenger.
        unsafe { self.loader.destroy_debug_utils_messenger(self.handle, None) }
    }
}

impl Core {
    /// Creates the instance with the extensions a surface needs (`surface_extensions`, empty
    /// when headless) and, when `validate`, the validation layer and messenger.
    pub fn new(validate: bool, surface_extensions: &[*const c_char]) -> Result<Core> {
        // SAFETY: loading the system's Vulkan loader runs its initialisation code; that is the
        // documented way to start Vulkan and there is no other library state to race with.
        let entry = unsafe { ash::Entry::load() }.map_err(|_| Error::NoDevice(NO_DEVICE.into()))?;
        let mut extensions: Vec<*const c_char> = surface_extensions.to_vec();
        let mut layers: Vec<*const c_char> = Vec::new();
        if validate {
            check_validation_layer(&entry)?;
            layers.push(VALIDATION_LAYER.as_ptr());
            extensions.push(ash::ext::debug_utils::NAME.as_ptr());
        }
        let instance = Instance(create_instance(&entry, &layers, &extensions, validate)?);
        let messenger = if validate {
            let loader = ash::ext::debug_utils::Instance::new(&entry, &instance.0);
            // SAFETY: plain Vulkan call; the callback is a 'static function.
            let handle =
                unsafe { loader.create_debug_utils_messenger(&messenger_create_info(), None) }
                    .map_err(Error::vulkan("creating the debug messenger"))?;
            Some(Messenger { loader, handle })
        } else {
            None
        };
        Ok(Core {
            _messenger: messenger,
            instance,
            entry,
        })
    }

    pub fn instance(&self) -> &ash::Instance {
        &self.instance.0
    }
}

/// `--validate` without the validation layer installed is a missing part of the Vulkan
/// setup, said in the package's words.
fn check_validation_layer(entry: &ash::Entry) -> Result<()> {
    // SAFETY: plain Vulkan query.
    let available = unsafe { entry.enumerate_instance_layer_properties() }
        .map_err(Error::vulkan("listing instance layers"))?;
    let found = available
        .iter()
        .any(|l| l.layer_name_as_c_str().ok() == Some(VALIDATION_LAYER));
    if found {
        Ok(())
    } else {
        Err(Error::NoDevice(
            "--validate needs the Khronos validation layer VK_LAYER_KHRONOS_validation \
             (Debian: vulkan-validationlayers)"
                .into(),
        ))
    }
}

fn create_instance(
    entry: &ash::Entry,
    layers: &[*const c_char],
    extensions: &[*const c_char],
    validate: bool,
) -> Result<ash::Instance> {
    let app_info = vk::ApplicationInfo::default()
        .application_name(c"personviewer")
        .application_version(1)
        .engine_name(c"personviewer")
        .api_version(vk::API_VERSION_1_1);
    let mut messenger_info = messenger_create_info();
    let mut instance_info = vk::InstanceCreateInfo::default()
        .application_info(&app_info)
        .enabled_layer_names(layers)
        .enabled_extension_names(extensions);
    if validate {
        // Chained into instance creation so that vkCreateInstance/vkDestroyInstance
        // themselves are validated too, before and after the messenger exists.
        instance_info = instance_info.push_next(&mut messenger_info);
    }
    // SAFETY: every pointer in instance_info refers to locals that outlive the call.
    unsafe { entry.create_instance(&instance_info, None) }.map_err(|e| {
        if e == vk::Result::ERROR_INCOMPATIBLE_DRIVER {
            Error::NoDevice(NO_DEVICE.into())
        } else {
            Error::vulkan("creating the Vulkan instance")(e)
        }
    })
}

fn messenger_create_info() -> vk::DebugUtilsMessengerCreateInfoEXT<'static> {
    vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(
            vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
                | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
        )
        .message_type(
            vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
        )
        .pfn_user_callback(Some(debug_callback))
}

/// Forwards a validation message to stderr with its id, and records errors.
unsafe extern "system" fn debug_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _kind: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    _user: *mut c_void,
) -> vk::Bool32 {
    let is_error = severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR);
    if is_error {
        VALIDATION_ERROR.store(true, Ordering::SeqCst);
    }
    // SAFETY: the layer passes a valid callback-data struct for the duration of the call,
    // whose strings are NUL-terminated or null.
    let (id_name, id_number, message) = unsafe {
        let data = &*data;
        let text = |p: *const c_char| -> Cow<'_, str> {
            if p.is_null() {
                Cow::Borrowed("")
            } else {
                CStr::from_ptr(p).to_string_lossy()
            }
        };
        (
            text(data.p_message_id_name).into_owned(),
            data.message_id_number,
            text(data.p_message).into_owned(),
        )
    };
    let level = if is_error { "error" } else { "warning" };
    eprintln!("personviewer: validation {level} [{id_name} {id_number:#x}]: {message}");
    vk::FALSE
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The exit status 3 of `--validate` rests on this: an ERROR message sets the flag.
    #[test]
    fn an_error_message_is_remembered() {
        let message = c"a test error";
        let id = c"Test-Id";
        let data = vk::DebugUtilsMessengerCallbackDataEXT::default()
            .message(message)
            .message_id_name(id);
        // SAFETY: `data` is a valid callback-data struct with NUL-terminated strings.
        let warning = unsafe {
            debug_callback(
                vk::DebugUtilsMessageSeverityFlagsEXT::WARNING,
                vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION,
                &data,
                std::ptr::null_mut(),
            )
        };
        assert_eq!(
            warning,
            vk::FALSE,
            "the call being validated is not aborted"
        );
        assert!(!validation_error_reported(), "a warning is not an error");
        // SAFETY: as above.
        unsafe {
            debug_callback(
                vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
                vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION,
                &data,
                std::ptr::null_mut(),
            )
        };
        assert!(validation_error_reported(), "an error sets the flag");
    }
}
