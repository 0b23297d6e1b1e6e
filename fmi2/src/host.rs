//! The importer's side of the FMI 2.0 callbacks: what a host passes to `fmi2Instantiate`.
//!
//! The native co-simulation master (`smartbeam cosim`), the fuzz harness and the
//! in-process C-ABI tests all load FMUs; they share these callbacks instead of each
//! declaring its own.
//!
//! **The logger is C-variadic.** FMI 2.0 declares `fmi2CallbackLogger` as
//! `void logger(env, instanceName, status, category, message, ...)`, where `message` is a
//! printf format. Stable Rust cannot define a variadic function, so the callback itself
//! is a few lines of C (`csrc/host_logger.c`, built by `build.rs`): it formats the
//! message with `vsnprintf` and forwards the finished text to a non-variadic Rust
//! function whose address, with the receiver, sits in the component environment
//! ([`HostCallbacks`]). Its signature is checked at compile time against fmi-sys's
//! `fmi2CallbackLogger`. An FMU that passes a finished message with `%` escaped as
//! `%%` (ours do, see [`crate::logging`]) thus arrives with its `%` back, exactly as a C
//! importer would show it.
//!
//! `allocateMemory` / `freeMemory` are the C library's `calloc` / `free` (FMI 2.0 requires
//! both to be given); `stepFinished` is NULL (no asynchronous steps).

use std::ffi::{c_char, c_uint, c_void, CStr};
use std::sync::Mutex;

use fmi_sys::fmi2 as sys;

extern "C" {
    /// `csrc/host_logger.c`: formats `message` with its variadic arguments and calls
    /// `env->forward(env->ctx, instance, status, category, text)`.
    fn smartbeam_fmi2_host_logger(
        env: sys::fmi2ComponentEnvironment,
        instance: sys::fmi2String,
        status: sys::fmi2Status,
        category: sys::fmi2String,
        message: sys::fmi2String,
        ...
    );
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(p: *mut c_void);
}

// The C logger has exactly the header's type.
const _: sys::fmi2CallbackLogger = Some(smartbeam_fmi2_host_logger);

/// The non-variadic function the C logger forwards a formatted message to.
type Forward = unsafe extern "C" fn(
    ctx: *mut c_void,
    instance: *const c_char,
    status: c_uint,
    category: *const c_char,
    message: *const c_char,
);

/// The component environment as `csrc/host_logger.c` reads it (same layout).
#[repr(C)]
struct LogEnv {
    forward: Forward,
    ctx: *mut c_void,
}

/// One message an FMU logged.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogRecord {
    /// The instance name the FMU gave.
    pub instance: String,
    /// The status it logged with (fmi2OK … fmi2Fatal).
    pub status: sys::fmi2Status,
    /// The log category (e.g. `logStatusError`).
    pub category: String,
    /// The formatted message.
    pub message: String,
}

/// Receives the messages of the instances created with one [`HostCallbacks`]. Called
/// from the FMU's thread; a panic is caught before it reaches the FMU.
pub trait MessageSink: Send + Sync {
    /// One formatted message.
    fn message(&self, record: LogRecord);
}

/// The `fmi2CallbackFunctions` an importer hands to `fmi2Instantiate`, with the sink its
/// log messages go to. The struct and the environment are boxed, so their addresses are
/// stable: keep this value alive as long as any instance created with it.
pub struct HostCallbacks<S: MessageSink> {
    functions: Box<sys::fmi2CallbackFunctions>,
    _env: Box<LogEnv>,
    sink: Box<S>,
}

// SAFETY: the raw pointers inside point to the boxed env and sink owned by this value;
// the sink is Send + Sync and the rest is immutable after construction.
unsafe impl<S: MessageSink> Send for HostCallbacks<S> {}
// SAFETY: as above.
unsafe impl<S: MessageSink> Sync for HostCallbacks<S> {}

unsafe fn lossy(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        // SAFETY: the FMU passes NUL-terminated strings (checked for NULL above).
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

unsafe extern "C" fn forward<S: MessageSink>(
    ctx: *mut c_void,
    instance: *const c_char,
    status: c_uint,
    category: *const c_char,
    message: *const c_char,
) {
    // Never unwind into the FMU.
    let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        // SAFETY: ctx is the boxed sink of the HostCallbacks that built this env.
        let sink = unsafe { &*(ctx as *const S) };
        // SAFETY: NUL-terminated or NULL, per FMI 2.0.
        let record = unsafe {
            LogRecord {
                instance: lossy(instance),
                status,
                category: lossy(category),
                message: lossy(message),
            }
        };
        sink.message(record);
    }));
}

unsafe extern "C" fn allocate(n: usize, size: usize) -> *mut c_void {
    // SAFETY: the C library's calloc.
    unsafe { calloc(n, size) }
}

unsafe extern "C" fn release(p: *mut c_void) {
    // SAFETY: p came from `allocate` (or is NULL), as FMI 2.0 requires.
    unsafe { free(p) }
}

impl<S: MessageSink> HostCallbacks<S> {
    /// Callbacks whose logger sends every message to `sink`.
    pub fn new(sink: S) -> Self {
        let sink = Box::new(sink);
        let env = Box::new(LogEnv {
            forward: forward::<S>,
            ctx: &*sink as *const S as *mut c_void,
        });
        let functions = Box::new(sys::fmi2CallbackFunctions {
            logger: Some(smartbeam_fmi2_host_logger),
            allocateMemory: Some(allocate),
            freeMemory: Some(release),
            stepFinished: None,
            componentEnvironment: &*env as *const LogEnv as *mut c_void,
        });
        HostCallbacks {
            functions,
            _env: env,
            sink,
        }
    }

    /// The pointer to pass as `functions` to `fmi2Instantiate`.
    pub fn functions(&self) -> *const sys::fmi2CallbackFunctions {
        &*self.functions
    }

    /// The sink the messages go to.
    pub fn sink(&self) -> &S {
        &self.sink
    }
}

/// A sink that keeps every message (or the last `keep` of them) for inspection.
#[derive(Debug, Default)]
pub struct Recorder {
    keep: Option<usize>,
    records: Mutex<Vec<LogRecord>>,
}

impl Recorder {
    /// Keeps every message.
    pub fn new() -> Self {
        Recorder::default()
    }

    /// Keeps only the last `keep` messages.
    pub fn keeping(keep: usize) -> Self {
        Recorder {
            keep: Some(keep),
            records: Mutex::new(Vec::new()),
        }
    }

    /// A copy of the messages kept.
    pub fn records(&self) -> Vec<LogRecord> {
        self.records.lock().map(|r| r.clone()).unwrap_or_default()
    }

    /// How many messages are kept right now.
    pub fn len(&self) -> usize {
        self.records.lock().map(|r| r.len()).unwrap_or(0)
    }

    /// Whether no message is kept.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The last message logged with status fmi2Error or worse, if any.
    pub fn last_error(&self) -> Option<LogRecord> {
        self.records
            .lock()
            .ok()?
            .iter()
            .rev()
            .find(|r| r.status >= sys::fmi2Status_fmi2Error)
            .cloned()
    }

    /// Forgets every message.
    pub fn clear(&self) {
        if let Ok(mut r) = self.records.lock() {
            r.clear();
        }
    }
}

impl MessageSink for Recorder {
    fn message(&self, record: LogRecord) {
        if let Ok(mut r) = self.records.lock() {
            if let Some(k) = self.keep {
                if r.len() >= k.max(1) {
                    r.remove(0);
                }
            }
            r.push(record);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ffi::CString;

    /// Calls the C logger the way a C FMU would, with real variadic arguments: the
    /// message arrives formatted (the independent truth is Rust's own formatting).
    #[test]
    fn variadic_arguments_are_formatted() {
        let cb = HostCallbacks::new(Recorder::new());
        // SAFETY: the callback struct is live; all strings are NUL-terminated.
        let f = unsafe { &*cb.functions() };
        let name = CString::new("inst").unwrap();
        let cat = CString::new("logEvents").unwrap();
        let fmt = CString::new("x = %d, y = %.3f, s = %s, 100%% done").unwrap();
        let s = CString::new("beam").unwrap();
        unsafe {
            (f.logger.unwrap())(
                f.componentEnvironment,
                name.as_ptr(),
                sys::fmi2Status_fmi2Warning,
                cat.as_ptr(),
                fmt.as_ptr(),
                42 as std::ffi::c_int,
                2.5f64,
                s.as_ptr(),
            )
        };
        // A message longer than the C side's 1 KiB stack buffer takes the heap path.
        let long = "a".repeat(5000);
        let fmt2 = CString::new(format!("%s{long}")).unwrap();
        let pre = CString::new("pre:").unwrap();
        unsafe {
            (f.logger.unwrap())(
                f.componentEnvironment,
                name.as_ptr(),
                sys::fmi2Status_fmi2Error,
                cat.as_ptr(),
                fmt2.as_ptr(),
                pre.as_ptr(),
            )
        };
        let r = cb.sink().records();
        assert_eq!(r.len(), 2);
        assert_eq!(
            r[0],
            LogRecord {
                instance: "inst".into(),
                status: sys::fmi2Status_fmi2Warning,
                category: "logEvents".into(),
                message: format!("x = {}, y = {:.3}, s = {}, 100% done", 42, 2.5, "beam"),
            }
        );
        assert_eq!(r[1].message, format!("pre:{long}"));
        assert_eq!(cb.sink().last_error().unwrap().message.len(), 5004);
        // allocateMemory/freeMemory are the C library's, zeroed as calloc promises.
        let p = unsafe { (f.allocateMemory.unwrap())(4, 8) } as *mut u64;
        assert!(!p.is_null());
        assert_eq!(unsafe { std::slice::from_raw_parts(p, 4) }, &[0u64; 4]);
        unsafe { (f.freeMemory.unwrap())(p as *mut c_void) };
    }

    #[test]
    fn recorder_keeps_the_last_messages() {
        let r = Recorder::keeping(2);
        for k in 0..3 {
            r.message(LogRecord {
                instance: String::new(),
                status: sys::fmi2Status_fmi2OK,
                category: String::new(),
                message: k.to_string(),
            });
        }
        let m: Vec<String> = r.records().into_iter().map(|x| x.message).collect();
        assert_eq!(m, ["1", "2"]);
        assert!(r.last_error().is_none());
    }
}
