//! The one way every command writes its outputs: atomically, and with scratch
//! directories that never outlive the run that made them.
//!
//! * [`write_atomic`] / [`write_atomic_with`]: the bytes go to a hidden temporary file
//!   in the target's own directory (`.<name>.tmp-<pid>-<n>`), are flushed and fsynced,
//!   and the file is renamed over the target. A failure at any point (a full disk, a
//!   file-size limit, an error of the writer closure) removes the temporary file and
//!   leaves an existing target exactly as it was; readers never see a partial file.
//! * [`ScratchDir`]: a directory removed on drop. Its name carries the creating
//!   process's id, so [`ScratchDir::new_in`] also removes what a killed run (whose
//!   process is gone) left behind in the same parent, as does [`write_atomic_with`]
//!   for temporary files.
//! * [`OutputDir`]: a command's output directory, removed again when the run wrote
//!   nothing into it (a failed run leaves no empty directory).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// A failed write, naming the path and what was being done.
#[derive(Debug, thiserror::Error)]
#[error("{action} `{path}`: {source}")]
pub struct OutputError {
    /// What was being done (`writing`, `renaming into`, …).
    pub action: &'static str,
    /// The file or directory concerned.
    pub path: PathBuf,
    /// The operating system's error.
    #[source]
    pub source: std::io::Error,
}

fn err(action: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> OutputError {
    let path = path.to_path_buf();
    move |source| OutputError {
        action,
        path,
        source,
    }
}

/// A number unique within this process, for temporary names.
fn next_serial() -> u64 {
    static N: AtomicU64 = AtomicU64::new(0);
    N.fetch_add(1, Ordering::Relaxed)
}

/// The names of the entries of `dir`, sorted: what a caller (or a test) checks to see
/// that a failed write left no temporary file behind.
pub fn entry_names(dir: &Path) -> std::io::Result<Vec<String>> {
    let mut names = std::fs::read_dir(dir)?
        .map(|e| Ok(e?.file_name().to_string_lossy().into_owned()))
        .collect::<std::io::Result<Vec<String>>>()?;
    names.sort();
    Ok(names)
}

/// Whether process `pid` is alive (Linux: `/proc/<pid>` exists).
fn process_alive(pid: u32) -> bool {
    pid == std::process::id() || Path::new(&format!("/proc/{pid}")).exists()
}

/// Removes entries of `dir` named `<prefix><pid>-<n>…` whose process is gone
/// (best effort: what cannot be removed is left).
fn remove_orphans(dir: &Path, prefix: &str) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(rest) = name.to_str().and_then(|n| n.strip_prefix(prefix)) else {
            continue;
        };
        let Some(pid) = rest.split('-').next().and_then(|p| p.parse::<u32>().ok()) else {
            continue;
        };
        if !process_alive(pid) {
            let p = e.path();
            let _ = if p.is_dir() {
                std::fs::remove_dir_all(&p)
            } else {
                std::fs::remove_file(&p)
            };
        }
    }
}

/// The directory a target file lives in (`.` for a bare file name).
fn parent_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Writes `bytes` to `path` atomically (see the module doc).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// Writes `path` atomically from a closure that streams into a buffered writer (see the
/// module doc); the target directory must exist. An error of the closure is reported
/// as a failed write of `path`.
pub fn write_atomic_with(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<(), OutputError> {
    write_atomic_via(path, |tmp| {
        let file = std::fs::File::create(tmp)?;
        let mut w = std::io::BufWriter::new(file);
        write(&mut w)?;
        w.into_inner().map_err(|e| e.into_error())?;
        Ok(())
    })
}

/// Writes `path` atomically through a closure given the temporary file's *name*: it
/// creates and fills that file (same directory, same extension as `path`), which is then
/// fsynced and renamed over `path`, or removed when anything fails. The one mechanism
/// under [`write_atomic_with`]; public so that the tests check it with a writer of
/// their own.
pub fn write_atomic_via(
    path: &Path,
    write: impl FnOnce(&Path) -> std::io::Result<()>,
) -> Result<(), OutputError> {
    let dir = parent_of(path);
    let name = path
        .file_name()
        .ok_or_else(|| OutputError {
            action: "writing",
            path: path.to_path_buf(),
            source: std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a file name"),
        })?
        .to_string_lossy()
        .into_owned();
    let prefix = format!(".{name}.tmp-");
    remove_orphans(dir, &prefix);
    // The target's extension is kept, for writers that pick a format by it.
    let ext = path
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    let tmp = dir.join(format!(
        "{prefix}{}-{}{ext}",
        std::process::id(),
        next_serial()
    ));
    let result = (|| {
        write(&tmp).map_err(err("writing", path))?;
        let file = std::fs::File::open(&tmp).map_err(err("writing", path))?;
        file.sync_all().map_err(err("syncing", path))?;
        std::fs::rename(&tmp, path).map_err(err("renaming into", path))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Creates `dir` (and its parents) for outputs, naming it in the error.
pub fn create_dir(dir: &Path) -> Result<(), OutputError> {
    std::fs::create_dir_all(dir).map_err(err("creating directory", dir))
}

/// A command's output directory: created (with missing parents) by
/// [`OutputDir::create`], and removed again on drop if the run put nothing in it,
/// so a failed run leaves no empty directory behind. Directories that existed
/// before are never removed.
#[derive(Debug)]
pub struct OutputDir {
    path: PathBuf,
    /// The directories this value created, innermost first.
    created: Vec<PathBuf>,
}

impl OutputDir {
    /// Creates `dir` and its missing parents (see the type's doc).
    pub fn create(dir: &Path) -> Result<OutputDir, OutputError> {
        let mut created = Vec::new();
        let mut p = Some(dir);
        while let Some(d) = p {
            if d.as_os_str().is_empty() || d.exists() {
                break;
            }
            created.push(d.to_path_buf());
            p = d.parent();
        }
        create_dir(dir)?;
        Ok(OutputDir {
            path: dir.to_path_buf(),
            created,
        })
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// `dir/name`.
    pub fn join(&self, name: impl AsRef<Path>) -> PathBuf {
        self.path.join(name)
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        // remove_dir refuses a non-empty directory: only empty ones go.
        for d in &self.created {
            if std::fs::remove_dir(d).is_err() {
                break;
            }
        }
    }
}

/// A scratch directory, removed with its content on drop (see the module doc).
#[derive(Debug)]
pub struct ScratchDir(PathBuf);

/// The name prefix of scratch directories.
pub const SCRATCH_PREFIX: &str = ".smartbeam-scratch-";

impl ScratchDir {
    /// A new scratch directory inside `parent` (which must exist), after removing the
    /// scratch directories of dead processes there. `tag` goes into the name to say
    /// what it is for.
    pub fn new_in(parent: &Path, tag: &str) -> Result<ScratchDir, OutputError> {
        remove_orphans(parent, SCRATCH_PREFIX);
        let p = parent.join(format!(
            "{SCRATCH_PREFIX}{}-{}-{tag}",
            std::process::id(),
            next_serial()
        ));
        std::fs::create_dir(&p).map_err(err("creating directory", &p))?;
        Ok(ScratchDir(p))
    }

    /// A new scratch directory in the system's temporary directory.
    pub fn new(tag: &str) -> Result<ScratchDir, OutputError> {
        Self::new_in(&std::env::temp_dir(), tag)
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl fmi2::import::UnpackDir for ScratchDir {
    fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for ScratchDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
