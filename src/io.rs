//! Writing files safely, and the stable hash that names configs and policies.
//!
//! Every output is written to a temporary file beside its target and renamed into place,
//! so a reader never sees half a file. A command that writes several files runs its work
//! in [`all_or_nothing`]: its writes are held in memory and land together at the end, or
//! (when the work or the writing fails) not at all, with every file that was there before
//! left byte-identical and no temporary file behind.
//!
//! Fault injection, for the test suite: with `SPOTDOG_FAULT=nospace@K` the K-th write
//! operation of the process (counting folder creations, file creations, writes, syncs,
//! links and renames from 1) fails with "No space left on device"; with
//! `SPOTDOG_FAULT=stall@K` the process prints `spotdog: fault stall at write point K`
//! to stderr and waits there forever, to be killed mid-write.

use std::cell::RefCell;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering};

/// A file that could not be written.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {}: {source}", path.display())]
pub struct WriteError {
    /// The file.
    pub path: PathBuf,
    /// Why.
    pub source: std::io::Error,
}

/// The environment variable that injects a write fault (see the module's doc).
pub const FAULT_VAR: &str = "SPOTDOG_FAULT";

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Fault {
    NoSpace(usize),
    Stall(usize),
}

fn fault() -> Option<Fault> {
    static FAULT: OnceLock<Option<Fault>> = OnceLock::new();
    *FAULT.get_or_init(|| {
        let v = std::env::var(FAULT_VAR).ok()?;
        let (kind, k) = v.split_once('@')?;
        let k = k.trim().parse().ok()?;
        match kind.trim() {
            "nospace" => Some(Fault::NoSpace(k)),
            "stall" => Some(Fault::Stall(k)),
            _ => None,
        }
    })
}

/// One write operation about to happen: counted, and failed or stalled when the fault
/// injection says so.
fn point() -> std::io::Result<()> {
    static COUNT: AtomicUsize = AtomicUsize::new(0);
    let Some(f) = fault() else { return Ok(()) };
    let k = COUNT.fetch_add(1, Ordering::SeqCst) + 1;
    match f {
        Fault::NoSpace(at) if at == k => Err(std::io::Error::from_raw_os_error(28)),
        Fault::Stall(at) if at == k => {
            eprintln!("spotdog: fault stall at write point {k}");
            loop {
                std::thread::sleep(std::time::Duration::from_secs(3600));
            }
        }
        _ => Ok(()),
    }
}

/// The folder a file lies in (`.` for a bare name).
fn folder_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// `.NAME.KIND-PID` beside `path`: a temporary or a backup of this process.
fn beside(path: &Path, kind: &str) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "out".into());
    folder_of(path).join(format!(".{name}.{kind}-{}", std::process::id()))
}

/// True for the name of a temporary or backup file that a `spotdog` process left behind
/// when it was killed mid-write (`.NAME.tmp-PID`, `.NAME.old-PID`).
pub fn is_leftover(name: &str) -> bool {
    let Some(rest) = name.strip_prefix('.') else { return false };
    ["tmp", "old"].iter().any(|kind| {
        rest.rsplit_once(&format!(".{kind}-")[..])
            .is_some_and(|(stem, pid)| !stem.is_empty() && !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit()))
    })
}

/// Removes the leftovers ([`is_leftover`]) of killed writes from `dir` (not recursing);
/// returns what it removed.
pub fn remove_leftovers(dir: &Path) -> Result<Vec<PathBuf>, WriteError> {
    let err = |source| WriteError { path: dir.to_path_buf(), source };
    let mut removed = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else { return Ok(removed) };
    for entry in entries {
        let path = entry.map_err(err)?.path();
        if path.file_name().and_then(|n| n.to_str()).is_some_and(is_leftover) {
            if path.is_dir() { std::fs::remove_dir_all(&path) } else { std::fs::remove_file(&path) }
                .map_err(|source| WriteError { path: path.clone(), source })?;
            removed.push(path);
        }
    }
    Ok(removed)
}

/// The writes of an [`all_or_nothing`] in progress on this thread: its files, in order.
#[derive(Default)]
struct Pending {
    depth: usize,
    files: Vec<(PathBuf, Vec<u8>)>,
}

thread_local! {
    static PENDING: RefCell<Option<Pending>> = const { RefCell::new(None) };
}

/// Runs `work`, holding every [`write_atomic`] it makes on this thread, then writes them
/// all ([`write_files`]) when it succeeds; when it fails, or the writing does, no file has
/// changed. Nested calls join the outermost.
pub fn all_or_nothing<T, E: From<WriteError>>(work: impl FnOnce() -> Result<T, E>) -> Result<T, E> {
    /// Leaves the transaction however `work` ends (a panic too): the outermost takes the
    /// held files, so none is held on this thread afterwards.
    struct Leave {
        outer: bool,
    }
    impl Leave {
        fn files(&self) -> Option<Vec<(PathBuf, Vec<u8>)>> {
            PENDING.with(|p| {
                let mut p = p.borrow_mut();
                if let Some(pending) = p.as_mut() {
                    pending.depth = pending.depth.saturating_sub(1);
                }
                if self.outer { p.take().map(|pending| pending.files) } else { None }
            })
        }
    }
    impl Drop for Leave {
        fn drop(&mut self) {
            if std::thread::panicking() {
                let _ = self.files();
            }
        }
    }
    let outer = PENDING.with(|p| {
        let mut p = p.borrow_mut();
        let pending = p.get_or_insert_with(Pending::default);
        pending.depth += 1;
        pending.depth == 1
    });
    let leave = Leave { outer };
    let result = work();
    let files = leave.files();
    std::mem::forget(leave);
    let value = result?;
    if let Some(files) = files {
        write_files(&files)?;
    }
    Ok(value)
}

/// Writes `bytes` to `path` atomically (a temporary file in the same folder, then a
/// rename); inside [`all_or_nothing`], at its end with the others.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    let held = PENDING.with(|p| {
        let mut p = p.borrow_mut();
        match p.as_mut() {
            Some(pending) => {
                pending.files.retain(|(q, _)| q != path);
                pending.files.push((path.to_path_buf(), bytes.to_vec()));
                true
            }
            None => false,
        }
    });
    if held { Ok(()) } else { write_files(&[(path.to_path_buf(), bytes.to_vec())]) }
}

/// Creates `dir` and its missing parents, each a write point; returns those it created,
/// the deepest last.
fn create_dirs(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut missing = Vec::new();
    let mut d = Some(dir);
    while let Some(p) = d.filter(|p| !p.as_os_str().is_empty() && !p.is_dir()) {
        missing.push(p.to_path_buf());
        d = p.parent();
    }
    let mut made = Vec::new();
    for p in missing.into_iter().rev() {
        match point().and_then(|()| std::fs::create_dir(&p)) {
            Ok(()) => made.push(p),
            // Another thread or process made it meanwhile (the runs of a sweep share
            // their folders): it is there, and not ours to remove.
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && p.is_dir() => {}
            Err(e) => {
                remove_dirs(&made);
                return Err(e);
            }
        }
    }
    Ok(made)
}

fn remove_dirs(made: &[PathBuf]) {
    for d in made.iter().rev() {
        let _ = std::fs::remove_dir(d);
    }
}

/// Creates `dir` (and its parents) as a counted write point: for a folder that must
/// exist before anything is written into it.
pub fn create_dir_all(dir: &Path) -> Result<(), WriteError> {
    create_dirs(dir).map(|_| ()).map_err(|source| WriteError { path: dir.to_path_buf(), source })
}

/// Writes `bytes` into a new temporary `tmp`: created, written in two halves (so that a
/// kill can stop it in the middle), synced.
fn write_temporary(tmp: &Path, bytes: &[u8]) -> std::io::Result<()> {
    point()?;
    let mut f = std::fs::File::create(tmp)?;
    let (a, b) = bytes.split_at(bytes.len() / 2);
    point()?;
    f.write_all(a)?;
    point()?;
    f.write_all(b)?;
    point()?;
    f.sync_all()
}

/// Writes `files` (path, bytes) together: every one to a temporary file first, then each
/// renamed into place in order, an existing file kept as a hard-linked backup until all
/// are in place. A failure at any point puts back every file as it was, removes the
/// folders it made and leaves no temporary file. (A kill leaves the files as they were
/// or as they are to be, one by one, in order, and at most a leftover temporary or
/// backup, [`is_leftover`].)
pub fn write_files(files: &[(PathBuf, Vec<u8>)]) -> Result<(), WriteError> {
    let mut made_dirs = Vec::new();
    let mut temps: Vec<PathBuf> = Vec::new();
    let fail = |path: &Path, source, temps: &[PathBuf], made_dirs: &[PathBuf]| {
        for t in temps {
            let _ = std::fs::remove_file(t);
        }
        remove_dirs(made_dirs);
        WriteError { path: path.to_path_buf(), source }
    };
    for (path, bytes) in files {
        match create_dirs(&folder_of(path)) {
            Ok(made) => made_dirs.extend(made),
            Err(e) => return Err(fail(path, e, &temps, &made_dirs)),
        }
        let tmp = beside(path, "tmp");
        temps.push(tmp.clone());
        if let Err(e) = write_temporary(&tmp, bytes) {
            return Err(fail(path, e, &temps, &made_dirs));
        }
    }
    // Into place, in order, each earlier version kept until all are there.
    let mut placed: Vec<(PathBuf, Option<PathBuf>)> = Vec::new();
    for ((path, _), tmp) in files.iter().zip(&temps) {
        if let Err(e) = place(path, tmp, &mut placed) {
            for (p, backup) in placed.iter().rev() {
                let _ = match backup {
                    Some(b) => std::fs::rename(b, p),
                    None => std::fs::remove_file(p),
                };
            }
            return Err(fail(path, e, &temps, &made_dirs));
        }
    }
    for (_, backup) in placed {
        if let Some(b) = backup {
            let _ = std::fs::remove_file(b);
        }
    }
    Ok(())
}

/// Renames `tmp` to `path`, hard-linking an existing `path` to a backup first (recorded in
/// `placed` with the path once it is in place).
fn place(path: &Path, tmp: &Path, placed: &mut Vec<(PathBuf, Option<PathBuf>)>) -> std::io::Result<()> {
    let backup = if path.is_file() {
        let b = beside(path, "old");
        let _ = std::fs::remove_file(&b);
        point()?;
        // A file system without hard links: no backup, the rename alone.
        std::fs::hard_link(path, &b).ok().map(|()| b)
    } else {
        None
    };
    let renamed = point().and_then(|()| std::fs::rename(tmp, path));
    if let Err(e) = renamed {
        if let Some(b) = &backup {
            let _ = std::fs::remove_file(b);
        }
        return Err(e);
    }
    placed.push((path.to_path_buf(), backup));
    Ok(())
}

/// Replaces the folder `dir` with one holding `files` (name, bytes): written into a
/// temporary folder beside it, then renamed into place after moving an earlier `dir`
/// aside; a failure leaves `dir` as it was and no temporary behind.
pub fn replace_folder(dir: &Path, files: &[(&str, &[u8])]) -> Result<(), WriteError> {
    let err = |source| WriteError { path: dir.to_path_buf(), source };
    let tmp = beside(dir, "tmp");
    let old = beside(dir, "old");
    let written = (|| {
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp)?;
        }
        point()?;
        std::fs::create_dir(&tmp)?;
        for (file, bytes) in files {
            write_temporary(&tmp.join(file), bytes)?;
        }
        if dir.exists() {
            point()?;
            std::fs::rename(dir, &old)?;
            if let Err(e) = point().and_then(|()| std::fs::rename(&tmp, dir)) {
                let _ = std::fs::rename(&old, dir);
                return Err(e);
            }
            let _ = std::fs::remove_dir_all(&old);
            Ok(())
        } else {
            point()?;
            std::fs::rename(&tmp, dir)
        }
    })();
    if written.is_err() {
        let _ = std::fs::remove_dir_all(&tmp);
    }
    written.map_err(err)
}

/// The 64-bit FNV-1a hash of `bytes` as 16 hex digits: stable across platforms and
/// versions (config hashes, policy fingerprints).
pub fn fnv1a_hex(bytes: impl IntoIterator<Item = u8>) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn leftovers_are_recognised_by_name() {
        assert!(is_leftover(".policy_latest.toml.tmp-1234"));
        assert!(is_leftover(".export.old-7"));
        assert!(!is_leftover("policy_latest.toml"));
        assert!(!is_leftover(".tmp-12"));
        assert!(!is_leftover(".notes.tmp-x"));
        assert!(!is_leftover("notes.tmp-12"));
    }

    #[test]
    fn a_panic_inside_all_or_nothing_holds_nothing_afterwards() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.txt");
        let panicked = std::panic::catch_unwind(|| {
            let _: Result<(), WriteError> = all_or_nothing(|| {
                write_atomic(&a, b"held").unwrap();
                panic!("the work panicked");
            });
        });
        assert!(panicked.is_err());
        assert!(!a.exists());
        // The next write is not held by a transaction that never ended.
        write_atomic(&a, b"written").unwrap();
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "written");
    }

    #[test]
    fn all_or_nothing_writes_nothing_when_the_work_fails() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a.txt"), dir.path().join("sub/b.txt"));
        std::fs::write(&a, "before").unwrap();
        let failed: Result<(), WriteError> = all_or_nothing(|| {
            write_atomic(&a, b"after")?;
            write_atomic(&b, b"new")?;
            Err(WriteError { path: b.clone(), source: std::io::Error::other("the work failed") })
        });
        assert!(failed.is_err());
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "before");
        assert!(!dir.path().join("sub").exists());
        let done: Result<(), WriteError> = all_or_nothing(|| {
            write_atomic(&a, b"after")?;
            all_or_nothing(|| write_atomic(&b, b"new"))
        });
        done.unwrap();
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "after");
        assert_eq!(std::fs::read_to_string(&b).unwrap(), "new");
        let names: Vec<String> =
            std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into()).collect();
        assert!(names.iter().all(|n| !is_leftover(n)), "{names:?}");
    }
}
