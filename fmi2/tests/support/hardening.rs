//! Helpers shared by the hardening tests of both FMU libraries
//! (`fmu-*/cdylib/tests/hardening.rs` include this file with `#[path]`): a scratch
//! directory, a serialized-state forger and the empty-call check.

/// A unique scratch directory (with a space in its name), removed on drop.
pub struct TempDir(pub std::path::PathBuf);

impl TempDir {
    /// `$TMPDIR/<tag>-<pid>-<k> x`, created.
    pub fn new(tag: &str) -> Self {
        static N: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let k = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let p = std::env::temp_dir().join(format!("{tag}-{}-{k} x", std::process::id()));
        std::fs::create_dir_all(&p).unwrap();
        TempDir(p)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Serialized state bytes with the time replaced by `time` and a valid checksum, as a
/// forger would write them (layout: `fmi2::serial`): the FMU's own writer refuses to
/// write a non-finite time, so only its reader can be tested with one.
pub fn with_time(bytes: &[u8], guid: &str, time: f64) -> Vec<u8> {
    use sha2::Digest;
    let (header, _) = fmi2::serial::decode(bytes, guid).expect("a valid state");
    assert!(header.time.is_finite());
    let g = guid.len();
    let mut b = bytes.to_vec();
    b[20 + g..28 + g].copy_from_slice(&time.to_bits().to_le_bytes());
    let n = b.len() - 32;
    let sum = sha2::Sha256::digest(&b[..n]);
    b[n..].copy_from_slice(&sum);
    b
}

/// The bits of `v` (for bit-identity asserts; not every includer uses it).
#[allow(dead_code)]
pub fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Asserts that the empty call (`nvr = 0`, NULL arrays) of every fmi2Get/fmi2Set type
/// (`get` or `set`) on the component `$c` returns fmi2OK; `$log` gives the last error
/// message for the failure text. The fmi2* functions are those in scope where the macro
/// is used (each FMU library exports its own); include this file with `#[macro_use]`
/// and use the macro inside an `unsafe` block (nvr = 0: the FMU must not read the arrays).
macro_rules! assert_empty_calls_ok {
    (get, $c:expr, $log:expr) => {
        assert_empty_calls_ok!(@each $c, $log, std::ptr::null_mut(),
            fmi2GetReal, fmi2GetInteger, fmi2GetBoolean, fmi2GetString)
    };
    (set, $c:expr, $log:expr) => {
        assert_empty_calls_ok!(@each $c, $log, std::ptr::null(),
            fmi2SetReal, fmi2SetInteger, fmi2SetBoolean, fmi2SetString)
    };
    (@each $c:expr, $log:expr, $null:expr, $($f:ident),+) => {
        $(
            let s = $f($c, std::ptr::null(), 0, $null);
            assert_eq!(s, sys::fmi2Status_fmi2OK, "{}(nvr = 0): {}", stringify!($f), $log);
        )+
    };
}
