//! The importer's side of FMI 3.0 logging for in-process tests and tools: an
//! `fmi3LogMessageCallback` that records every message of the instances created with
//! one [`Log`].

use std::ffi::{c_char, c_void, CStr};
use std::sync::Mutex;

use crate::sys;

/// One logged message: status, category, text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Record {
    /// fmi3OK … fmi3Fatal.
    pub status: sys::fmi3Status,
    /// The log category.
    pub category: String,
    /// The message.
    pub message: String,
}

/// A message recorder; pass [`Log::env`] and [`Log::callback`] to the instantiate
/// functions and keep the `Log` alive (boxed: its address is the environment) as long
/// as the instances.
#[derive(Debug, Default)]
pub struct Log {
    records: Mutex<Vec<Record>>,
}

unsafe fn lossy(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        // SAFETY: the FMU passes NUL-terminated strings.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

unsafe extern "C" fn record(
    env: *mut c_void,
    status: sys::fmi3Status,
    category: *const c_char,
    message: *const c_char,
) {
    let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        // SAFETY: env is the boxed Log given at instantiation.
        let log = unsafe { &*(env as *const Log) };
        let r = unsafe {
            Record {
                status,
                category: lossy(category),
                message: lossy(message),
            }
        };
        if let Ok(mut v) = log.records.lock() {
            v.push(r);
        }
    }));
}

impl Log {
    /// A new, boxed recorder.
    pub fn new() -> Box<Log> {
        Box::default()
    }

    /// The `instanceEnvironment` to pass.
    pub fn env(&self) -> sys::fmi3InstanceEnvironment {
        self as *const Log as *mut c_void
    }

    /// The `logMessage` callback to pass.
    pub fn callback(&self) -> sys::fmi3LogMessageCallback {
        Some(record)
    }

    /// A copy of the messages so far.
    pub fn records(&self) -> Vec<Record> {
        self.records.lock().map(|r| r.clone()).unwrap_or_default()
    }

    /// The last message with status fmi3Error or worse, if any.
    pub fn last_error(&self) -> Option<String> {
        self.records()
            .into_iter()
            .rev()
            .find(|r| r.status >= sys::fmi3Status_fmi3Error)
            .map(|r| r.message)
    }
}
