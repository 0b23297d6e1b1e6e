//! Writing outputs: atomic writes that leave the old file and no temporary when they
//! fail, output directories removed when left empty, orphans of dead processes
//! removed.

use smartbeam::output::{
    entry_names, write_atomic, write_atomic_via, write_atomic_with, OutputDir, ScratchDir,
    SCRATCH_PREFIX,
};
use std::io::Write;
use std::path::Path;

fn names(dir: &Path) -> Vec<String> {
    entry_names(dir).unwrap()
}

#[test]
fn a_write_that_fails_midway_leaves_the_old_file_and_no_temporary() {
    let d = ScratchDir::new("test").unwrap();
    let p = d.path().join("out.csv");
    write_atomic(&p, b"old content\n").unwrap();
    let e = write_atomic_with(&p, |w| {
        w.write_all(&vec![b'x'; 100_000])?;
        Err(std::io::Error::other("disk full (simulated)"))
    })
    .unwrap_err();
    assert!(e.to_string().contains("out.csv"), "{e}");
    assert!(e.to_string().contains("disk full"), "{e}");
    assert_eq!(std::fs::read(&p).unwrap(), b"old content\n");
    assert_eq!(names(d.path()), ["out.csv"]);
    write_atomic(&p, b"new").unwrap();
    assert_eq!(std::fs::read(&p).unwrap(), b"new");
    assert_eq!(names(d.path()), ["out.csv"]);
}

#[test]
fn a_path_writer_that_fails_leaves_the_old_file_and_no_temporary() {
    let d = ScratchDir::new("test").unwrap();
    let p = d.path().join("fig.png");
    write_atomic(&p, b"old").unwrap();
    let e = write_atomic_via(&p, |tmp| {
        assert_eq!(tmp.extension().unwrap(), "png");
        std::fs::write(tmp, b"half")?;
        Err(std::io::Error::other("encoder failed (simulated)"))
    })
    .unwrap_err();
    assert!(e.to_string().contains("fig.png"), "{e}");
    assert_eq!(std::fs::read(&p).unwrap(), b"old");
    assert_eq!(names(d.path()), ["fig.png"]);
}

#[test]
fn an_output_dir_left_empty_is_removed_an_existing_one_kept() {
    let d = ScratchDir::new("test").unwrap();
    let nested = d.path().join("a/b");
    drop(OutputDir::create(&nested).unwrap());
    assert!(!d.path().join("a").exists());
    {
        let o = OutputDir::create(&nested).unwrap();
        write_atomic(&o.join("f"), b"x").unwrap();
    }
    assert_eq!(std::fs::read(nested.join("f")).unwrap(), b"x");
    std::fs::remove_file(nested.join("f")).unwrap();
    drop(OutputDir::create(&nested).unwrap());
    assert!(nested.is_dir(), "a directory that existed before stays");
}

#[test]
fn a_missing_directory_is_an_error_naming_the_path() {
    let d = ScratchDir::new("test").unwrap();
    let p = d.path().join("no/such/dir/f.json");
    let e = write_atomic(&p, b"{}").unwrap_err();
    assert!(e.to_string().contains("f.json"), "{e}");
    assert!(!d.path().join("no").exists());
}

#[test]
fn orphans_of_dead_processes_are_removed_live_ones_kept() {
    let d = ScratchDir::new("test").unwrap();
    // pid 0 never names a user process; our own pid is alive.
    let dead_tmp = d.path().join(".f.txt.tmp-0-7");
    let dead_dir = d.path().join(format!("{SCRATCH_PREFIX}0-1-x"));
    let live_dir = d
        .path()
        .join(format!("{SCRATCH_PREFIX}{}-999-y", std::process::id()));
    std::fs::write(&dead_tmp, b"partial").unwrap();
    std::fs::create_dir(&dead_dir).unwrap();
    std::fs::create_dir(&live_dir).unwrap();
    write_atomic(&d.path().join("f.txt"), b"x").unwrap();
    assert!(!dead_tmp.exists());
    let s = ScratchDir::new_in(d.path(), "t").unwrap();
    assert!(!dead_dir.exists());
    assert!(live_dir.exists());
    let sp = s.path().to_path_buf();
    assert!(sp.is_dir());
    drop(s);
    assert!(!sp.exists());
}
