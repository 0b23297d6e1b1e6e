//! The importer's side of FMI 3.0 logging: one `fmi3LogMessageCallback` body
//! ([`callback`]) that hands every message of an instance to a [`Receiver`] (its
//! `instanceEnvironment`), with two receivers: [`Log`], which records the messages for
//! in-process tests and tools, and the importer's (`crate::import`), which passes them on
//! to `fmi2::import::LogSink` as the FMI 2.0 importer does.
//!
//! FMI 3.0's logger is not variadic (the message arrives formatted), so unlike FMI
//! 2.0's no C is needed.

use std::ffi::{c_char, c_void, CStr};
use std::sync::Mutex;

use crate::sys;

/// Receives the messages of the instances it is the environment of. Called from the
/// FMU's thread; a panic is caught before it reaches the FMU.
pub trait Receiver: Send + Sync {
    /// One message: status (fmi3OK … fmi3Fatal), category, text.
    fn receive(&self, status: sys::fmi3Status, category: String, message: String);
}

/// The `instanceEnvironment` that sends messages to `receiver` through [`callback`]:
/// keep `receiver` alive, at a fixed address, as long as the instances.
pub fn environment<R: Receiver>(receiver: &R) -> sys::fmi3InstanceEnvironment {
    receiver as *const R as *mut c_void
}

/// The `logMessage` callback for an environment made by [`environment`] of an `R`.
pub fn callback<R: Receiver>() -> sys::fmi3LogMessageCallback {
    Some(forward::<R>)
}

unsafe fn lossy(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        // SAFETY: the FMU passes NUL-terminated strings.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

unsafe extern "C" fn forward<R: Receiver>(
    env: *mut c_void,
    status: sys::fmi3Status,
    category: *const c_char,
    message: *const c_char,
) {
    if env.is_null() {
        return;
    }
    // Never unwind into the FMU.
    let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        // SAFETY: env is the receiver given at instantiation (see `environment`).
        let receiver = unsafe { &*(env as *const R) };
        // SAFETY: NUL-terminated or NULL, per FMI 3.0.
        let (category, message) = unsafe { (lossy(category), lossy(message)) };
        receiver.receive(status, category, message);
    }));
}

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

impl Receiver for Log {
    fn receive(&self, status: sys::fmi3Status, category: String, message: String) {
        if let Ok(mut v) = self.records.lock() {
            v.push(Record {
                status,
                category,
                message,
            });
        }
    }
}

impl Log {
    /// A new, boxed recorder.
    pub fn new() -> Box<Log> {
        Box::default()
    }

    /// The `instanceEnvironment` to pass.
    pub fn env(&self) -> sys::fmi3InstanceEnvironment {
        environment(self)
    }

    /// The `logMessage` callback to pass.
    pub fn callback(&self) -> sys::fmi3LogMessageCallback {
        callback::<Log>()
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
