//! Logging through the importer's `fmi2CallbackLogger`.
//!
//! The FMU declares the categories in [`LOG_CATEGORIES`] (they go into the
//! `<LogCategories>` of modelDescription.xml). Each is switched on or off per instance:
//! at fmi2Instantiate, `loggingOn = fmi2True` switches all on, otherwise only
//! `logStatusError` and `logStatusFatal` are on, so a host always learns why a call
//! failed. fmi2SetDebugLogging(on, 0, NULL) switches every category; with a list it
//! switches only the listed ones (FMI 2.0 §2.1.5). The host treats the message as a
//! printf format, so every `%` is sent as `%%`.
//!
//! The same [`Logger`] serves FMI 3.0 instances ([`Logger::new_fmi3`]): the callback is
//! then an `fmi3LogMessageCallback`, which takes no instance name and no format, so the
//! message is sent as it is (NUL bytes dropped). Categories and switches are the same.

use fmi_sys::fmi2 as sys;
use std::ffi::CString;

/// The log categories every smartbeam FMU declares: (name, description).
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    (
        "logEvents",
        "Model events: initialization, rebuilds, resets, state changes",
    ),
    ("logStatusWarning", "Calls that return fmi2Warning"),
    ("logStatusDiscard", "Calls that return fmi2Discard"),
    ("logStatusError", "Calls that return fmi2Error"),
    ("logStatusFatal", "Calls that return fmi2Fatal"),
    ("logCalls", "Every FMI function call"),
];

/// One declared log category.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(usize)]
pub enum Category {
    /// `logEvents`: initialization, rebuilds, resets and state changes of the model.
    Events = 0,
    /// `logStatusWarning`: why a call returned fmi2Warning.
    StatusWarning = 1,
    /// `logStatusDiscard`: why a call returned fmi2Discard.
    StatusDiscard = 2,
    /// `logStatusError`: why a call returned fmi2Error (on even with logging off).
    StatusError = 3,
    /// `logStatusFatal`: why a call returned fmi2Fatal (on even with logging off).
    StatusFatal = 4,
    /// `logCalls`: a trace of every FMI function call, for debugging an importer.
    Calls = 5,
}

impl Category {
    /// Category name as declared.
    pub fn name(self) -> &'static str {
        LOG_CATEGORIES[self as usize].0
    }

    /// The category a status message belongs to (None for fmi2OK).
    pub fn for_status(status: sys::fmi2Status) -> Option<Category> {
        match status {
            sys::fmi2Status_fmi2Warning => Some(Category::StatusWarning),
            sys::fmi2Status_fmi2Discard => Some(Category::StatusDiscard),
            sys::fmi2Status_fmi2Error => Some(Category::StatusError),
            sys::fmi2Status_fmi2Fatal => Some(Category::StatusFatal),
            _ => None,
        }
    }
}

/// Escapes a message for a printf-style logger: `%` → `%%`, NUL bytes dropped.
pub fn escape_percent(msg: &str) -> CString {
    let escaped: String = msg
        .chars()
        .filter(|&c| c != '\0')
        .flat_map(|c| if c == '%' { vec!['%', '%'] } else { vec![c] })
        .collect();
    CString::new(escaped).unwrap_or_default()
}

/// The host's logging callback, of the standard version the instance was created by.
#[derive(Debug, Clone, Copy)]
enum Callback {
    /// `fmi2CallbackLogger`: variadic, printf format, with the instance name.
    Fmi2(sys::fmi2CallbackLogger),
    /// `fmi3LogMessageCallback`: the plain message.
    Fmi3(fmi_sys::fmi3::fmi3LogMessageCallback),
}

/// The host's logger callback and the per-category switches of one instance.
#[derive(Debug, Clone)]
pub struct Logger {
    callback: Callback,
    env: sys::fmi2ComponentEnvironment,
    instance_name: CString,
    enabled: [bool; LOG_CATEGORIES.len()],
    category_names: Vec<CString>,
}

// SAFETY: the environment pointer is opaque host data that FMI 2.0 requires to be
// passed back unchanged; the host is responsible for its thread-safety, and the
// standard forbids concurrent calls into one instance.
unsafe impl Send for Logger {}

impl Logger {
    /// A logger with the instantiate-time default switches (see the module doc).
    pub fn new(
        callback: sys::fmi2CallbackLogger,
        env: sys::fmi2ComponentEnvironment,
        instance_name: &str,
        logging_on: bool,
    ) -> Self {
        Self::with_callback(Callback::Fmi2(callback), env, instance_name, logging_on)
    }

    /// A logger for an FMI 3.0 instance (fmi3Instantiate*'s `instanceEnvironment` and
    /// `logMessage`), with the same default switches.
    pub fn new_fmi3(
        callback: fmi_sys::fmi3::fmi3LogMessageCallback,
        env: fmi_sys::fmi3::fmi3InstanceEnvironment,
        instance_name: &str,
        logging_on: bool,
    ) -> Self {
        Self::with_callback(Callback::Fmi3(callback), env, instance_name, logging_on)
    }

    fn with_callback(
        callback: Callback,
        env: sys::fmi2ComponentEnvironment,
        instance_name: &str,
        logging_on: bool,
    ) -> Self {
        let mut enabled = [logging_on; LOG_CATEGORIES.len()];
        enabled[Category::StatusError as usize] = true;
        enabled[Category::StatusFatal as usize] = true;
        Logger {
            callback,
            env,
            instance_name: escape_percent(instance_name),
            enabled,
            category_names: LOG_CATEGORIES
                .iter()
                .map(|(n, _)| CString::new(*n).expect("static name"))
                .collect(),
        }
    }

    /// Whether messages of `cat` are currently sent.
    pub fn is_enabled(&self, cat: Category) -> bool {
        self.enabled[cat as usize]
    }

    /// fmi2SetDebugLogging: switch all categories (empty list) or the listed ones.
    /// Returns the first unknown category name, if any (nothing is changed then).
    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Result<(), String> {
        if categories.is_empty() {
            self.enabled = [on; LOG_CATEGORIES.len()];
            return Ok(());
        }
        let mut idx = Vec::with_capacity(categories.len());
        for c in categories {
            match LOG_CATEGORIES.iter().position(|(n, _)| n == c) {
                Some(k) => idx.push(k),
                None => return Err(c.clone()),
            }
        }
        for k in idx {
            self.enabled[k] = on;
        }
        Ok(())
    }

    /// Sends `msg` with `status` under `cat` if the category is on and a callback exists.
    /// The FMI 2.0 and 3.0 status codes OK … Fatal are the same numbers.
    pub fn log(&self, status: sys::fmi2Status, cat: Category, msg: &str) {
        if !self.is_enabled(cat) {
            return;
        }
        let callback = match self.callback {
            Callback::Fmi2(cb) => cb,
            Callback::Fmi3(cb) => {
                if let Some(cb) = cb {
                    let m = CString::new(msg.replace('\0', "")).unwrap_or_default();
                    // SAFETY: the host supplied this callback for exactly this use; both
                    // strings are NUL-terminated and live across the call.
                    unsafe {
                        cb(
                            self.env,
                            status as fmi_sys::fmi3::fmi3Status,
                            self.category_names[cat as usize].as_ptr(),
                            m.as_ptr(),
                        )
                    };
                }
                return;
            }
        };
        if let Some(cb) = callback {
            let m = escape_percent(msg);
            // SAFETY: the host supplied this callback for exactly this use; all strings
            // are NUL-terminated and live across the call.
            unsafe {
                cb(
                    self.env,
                    self.instance_name.as_ptr(),
                    status,
                    self.category_names[cat as usize].as_ptr(),
                    m.as_ptr(),
                )
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_is_doubled() {
        assert_eq!(
            escape_percent("50% of %s\0x").to_str().unwrap(),
            "50%% of %%sx"
        );
    }

    #[test]
    fn category_switching() {
        let mut l = Logger::new(None, std::ptr::null_mut(), "i", false);
        assert!(l.is_enabled(Category::StatusError));
        assert!(!l.is_enabled(Category::Events));
        l.set_debug_logging(true, &["logEvents".into()]).unwrap();
        assert!(l.is_enabled(Category::Events));
        assert!(!l.is_enabled(Category::Calls));
        assert_eq!(
            l.set_debug_logging(true, &["nope".into()]),
            Err("nope".into())
        );
        l.set_debug_logging(false, &[]).unwrap();
        assert!(!l.is_enabled(Category::StatusError));
        l.set_debug_logging(true, &[]).unwrap();
        assert!(l.is_enabled(Category::Calls));
    }
}
