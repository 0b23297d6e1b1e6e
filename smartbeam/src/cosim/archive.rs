//! Naming an FMU's files by their archive: an unpacked copy lives in a scratch
//! directory that is gone when the user reads the message.

use std::path::Path;

use fmi2::import::ImportError;

/// An FMU's error with the paths into its unpacked copy (a scratch directory that
/// is gone when the user reads the message) written as `<archive>!/<path inside>`.
pub(super) fn in_archive(e: ImportError, archive: &Path) -> ImportError {
    match e {
        ImportError::Call {
            fmu,
            function,
            status,
            log,
        } => ImportError::Call {
            fmu,
            function,
            status,
            log: name_the_archive(&log, archive),
        },
        e => e,
    }
}

/// Replaces every `<dir>/.smartbeam-scratch-…` directory in `text` by `archive!`.
/// Public so that the tests check it on a message of their own.
pub fn name_the_archive(text: &str, archive: &Path) -> String {
    let marker = format!("/{}", crate::output::SCRATCH_PREFIX);
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(i) = rest.find(&marker) {
        // The path starts after the last delimiter before the marker.
        let start = rest[..i]
            .rfind(|c: char| c.is_whitespace() || "`'\"(".contains(c))
            .map_or(0, |k| k + 1);
        let after = &rest[i + marker.len()..];
        let end = i + marker.len() + after.find('/').unwrap_or(after.len());
        out.push_str(&rest[..start]);
        out.push_str(&format!("{}!", archive.display()));
        rest = &rest[end..];
    }
    out.push_str(rest);
    out
}
