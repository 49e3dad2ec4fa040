//! Write-then-rename, so that nothing rph writes is ever seen half-written.
//!
//! A file is written to a temporary name in the same directory (same file system, so the rename is
//! atomic), flushed to disk, then renamed over the target. A directory of outputs is built under a
//! temporary name beside the target and renamed into place by [`AtomicDir::commit`]: everything a
//! command writes goes into the temporary directory first, so the one rename is the commit point and a
//! run killed at any moment leaves either the old state or the complete new directory. Dropping an
//! uncommitted [`AtomicDir`] removes the temporary directory (and any parent directories it created).
//!
//! Missing parents of a target are created (a user's `--out out/demo` just works). A run killed with
//! SIGKILL cannot clean up: the next run writing beside the same target removes the hidden
//! `.NAME.partial-PID-N` / `.NAME.tmp-PID-N` leftovers whose process is gone, and moves a
//! `.NAME.old-PID-N` (a replaced directory caught between its two renames) back into place when the
//! target is missing. Errors name the path the user gave, never a temporary one.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// The tags of the hidden temporary names: a directory being built, a file being written, a replaced
/// directory moved aside.
const TAGS: [&str; 3] = ["partial", "tmp", "old"];

/// Adds the path to an I/O error's message, keeping its kind.
pub(crate) fn with_path(path: &Path, what: &str, e: io::Error) -> io::Error {
    io::Error::new(e.kind(), format!("{}: {what}: {e}", path.display()))
}

/// A fresh hidden name beside `target`: `.NAME.TAG-PID-N`.
fn sibling(target: &Path, tag: &str) -> io::Result<PathBuf> {
    let name = file_name(target)?;
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let tmp = format!(".{name}.{tag}-{}-{n}", std::process::id());
    Ok(target.with_file_name(tmp))
}

fn file_name(target: &Path) -> io::Result<String> {
    match target.file_name() {
        Some(n) => Ok(n.to_string_lossy().into_owned()),
        None => Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{}: expected a path ending in a file or directory name", target.display()),
        )),
    }
}

/// The directory that holds `path` ("." for a bare file name).
fn parent_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Flushes a directory entry change (the rename) to disk where the platform allows it.
fn sync_dir(dir: &Path) {
    // Opening a directory for sync works on Unix; elsewhere it fails and there is nothing to do.
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

/// Creates the missing ancestors of `target` and returns the ones it created, deepest last, so that a
/// run that ends without output can remove them again. An ancestor that exists but is not a directory
/// is an error naming the path the user gave.
fn create_parents(target: &Path) -> io::Result<Vec<PathBuf>> {
    let mut missing = Vec::new();
    let mut p = parent_of(target);
    loop {
        match fs::symlink_metadata(p) {
            Ok(m) if m.is_dir() || (m.file_type().is_symlink() && p.is_dir()) => break,
            Ok(_) => {
                return Err(io::Error::new(
                    io::ErrorKind::NotADirectory,
                    format!("{}: cannot create it: {} is not a directory", target.display(), p.display()),
                ));
            }
            Err(e) if e.kind() == io::ErrorKind::NotFound => missing.push(p.to_path_buf()),
            Err(e) => return Err(with_path(target, &format!("cannot inspect its parent {}", p.display()), e)),
        }
        match p.parent() {
            Some(q) if !q.as_os_str().is_empty() => p = q,
            _ => break,
        }
    }
    missing.reverse();
    let mut created = Vec::new();
    for dir in missing {
        if let Err(e) = fs::create_dir(&dir) {
            if e.kind() == io::ErrorKind::AlreadyExists && dir.is_dir() {
                continue; // made by someone else meanwhile
            }
            remove_created(&created);
            return Err(with_path(target, &format!("cannot create its parent directory {}", dir.display()), e));
        }
        created.push(dir);
    }
    Ok(created)
}

/// Removes parent directories made by [`create_parents`], deepest first, where they are still empty.
fn remove_created(created: &[PathBuf]) {
    for dir in created.iter().rev() {
        let _ = fs::remove_dir(dir);
    }
}

/// Whether the process `pid` is still running. Where that cannot be told (no `/proc`), every process
/// counts as running, so that nothing is removed that might be in use.
fn process_alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    let proc_root = Path::new("/proc");
    !proc_root.join("self").exists() || proc_root.join(pid.to_string()).exists()
}

/// Parses `.NAME.TAG-PID-N` for this `name`: the tag and the PID.
fn parse_leftover<'a>(entry: &'a str, name: &str) -> Option<(&'a str, u32)> {
    let rest = entry.strip_prefix('.')?.strip_prefix(name)?.strip_prefix('.')?;
    let (tag, rest) = rest.split_once('-')?;
    let (pid, n) = rest.split_once('-')?;
    if !TAGS.contains(&tag) || n.is_empty() || !n.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    Some((tag, pid.parse().ok()?))
}

/// Removes the leftovers of killed runs beside `target` (see the module docs). Best effort: a leftover
/// that cannot be removed is left for the next run and never fails this one.
pub fn remove_stale(target: &Path) {
    let Ok(name) = file_name(target) else { return };
    let Ok(entries) = fs::read_dir(parent_of(target)) else { return };
    for entry in entries.flatten() {
        let entry_name = entry.file_name().to_string_lossy().into_owned();
        let Some((tag, pid)) = parse_leftover(&entry_name, &name) else { continue };
        if process_alive(pid) {
            continue;
        }
        let path = entry.path();
        if tag == "old" && fs::symlink_metadata(target).is_err() {
            // Killed between moving the old directory aside and moving the new one in: restore the old.
            if fs::rename(&path, target).is_ok() {
                continue;
            }
        }
        match fs::symlink_metadata(&path) {
            Ok(m) if m.is_dir() => drop(fs::remove_dir_all(&path)),
            Ok(_) => drop(fs::remove_file(&path)),
            Err(_) => {}
        }
    }
}

/// Writes `path` atomically: `write` fills a buffered temporary file beside it, which is then synced
/// and renamed over `path`. On any error the temporary file is removed and `path` is untouched. The
/// parent directory must exist (see [`OutputFile`] for a user's output path).
pub fn write_file_with(path: &Path, write: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>) -> io::Result<()> {
    remove_stale(path);
    let tmp = sibling(path, "tmp")?;
    let file = File::create_new(&tmp).map_err(|e| with_path(path, "cannot create", e))?;
    finish_file(file, &tmp, path, write)
}

/// Fills the open temporary file `tmp`, syncs it and renames it to `path`; removes `tmp` on error.
fn finish_file(
    file: File,
    tmp: &Path,
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>,
) -> io::Result<()> {
    let result = (|| {
        let mut w = BufWriter::new(file);
        write(&mut w).map_err(|e| with_path(path, "cannot write", e))?;
        let file = w.into_inner().map_err(|e| with_path(path, "cannot write", e.into_error()))?;
        file.sync_all().map_err(|e| with_path(path, "cannot sync", e))?;
        drop(file);
        fs::rename(tmp, path).map_err(|e| with_path(path, "cannot rename into place", e))
    })();
    if result.is_err() {
        let _ = fs::remove_file(tmp);
    } else {
        sync_dir(parent_of(path));
    }
    result
}

/// Writes `bytes` to `path` atomically (see [`write_file_with`]).
pub fn write_file(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_file_with(path, |w| w.write_all(bytes))
}

/// What [`AtomicDir::create`] and [`OutputFile::create`] do when the target already exists.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Existing {
    /// Refuse (the default): an existing file or non-empty directory is an error, nothing is written.
    #[default]
    Refuse,
    /// Replace the old output as a whole at commit time.
    Replace,
}

impl Existing {
    /// `Replace` when the user passed `--force`.
    pub fn from_force(force: bool) -> Self {
        if force { Existing::Replace } else { Existing::Refuse }
    }
}

/// A user's output file, opened under a temporary name before any work is done (so that a missing or
/// read-only directory, or an existing file without `--force`, is reported at once) and renamed into
/// place by [`OutputFile::commit_with`]. Dropped uncommitted, it leaves nothing behind.
#[derive(Debug)]
pub struct OutputFile {
    target: PathBuf,
    tmp: PathBuf,
    file: Option<File>,
    existing: Existing,
    created_parents: Vec<PathBuf>,
}

/// Checks that a file target may be (re)placed: absent, or an existing file with `Replace`.
fn check_file_target(target: &Path, existing: Existing) -> io::Result<()> {
    match fs::symlink_metadata(target) {
        // Absent, or under a file (then creating its parents says so).
        Err(e) if matches!(e.kind(), io::ErrorKind::NotFound | io::ErrorKind::NotADirectory) => Ok(()),
        Err(e) => Err(with_path(target, "cannot inspect", e)),
        Ok(m) if m.is_dir() => Err(io::Error::new(
            io::ErrorKind::AlreadyExists,
            format!("{}: is a directory, expected a file name to write", target.display()),
        )),
        Ok(_) if existing == Existing::Refuse => Err(io::Error::new(
            io::ErrorKind::AlreadyExists,
            format!("{}: exists (pass --force to replace it)", target.display()),
        )),
        Ok(_) => Ok(()),
    }
}

impl OutputFile {
    /// Checks `target`, creates its missing parents and the temporary file beside it.
    pub fn create(target: &Path, existing: Existing) -> io::Result<Self> {
        check_file_target(target, existing)?;
        let created_parents = create_parents(target)?;
        remove_stale(target);
        let tmp = sibling(target, "tmp")?;
        match File::create_new(&tmp) {
            Ok(file) => {
                Ok(OutputFile { target: target.to_path_buf(), tmp, file: Some(file), existing, created_parents })
            }
            Err(e) => {
                remove_created(&created_parents);
                Err(with_path(target, "cannot create", e))
            }
        }
    }

    /// The final location.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// A second handle on the temporary file, for writers that stream into it (a USB capture).
    pub fn file(&self) -> io::Result<File> {
        match &self.file {
            Some(f) => f.try_clone().map_err(|e| with_path(&self.target, "cannot open", e)),
            None => Err(io::Error::other("output file already committed")),
        }
    }

    /// Syncs what was written through [`OutputFile::file`] and renames it into place.
    pub fn commit(self) -> io::Result<PathBuf> {
        self.commit_with(|_| Ok(()))
    }

    /// Writes the content, syncs it and renames it into place (re-checking the target first).
    pub fn commit_with(mut self, write: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>) -> io::Result<PathBuf> {
        check_file_target(&self.target, self.existing)?;
        let file = self.file.take().ok_or_else(|| io::Error::other("output file already committed"))?;
        finish_file(file, &self.tmp, &self.target, write)?;
        self.created_parents.clear();
        Ok(self.target.clone())
    }
}

impl Drop for OutputFile {
    fn drop(&mut self) {
        if self.file.take().is_some() || fs::symlink_metadata(&self.tmp).is_ok() {
            let _ = fs::remove_file(&self.tmp);
            remove_created(&self.created_parents);
        }
    }
}

/// A directory built under a temporary name and renamed into place by [`AtomicDir::commit`].
///
/// Readers see either the old state (nothing, or the replaced directory) or the complete new one.
/// Commands create it before any long work, so that a refusal comes at once, and write every output
/// (reports included) into it before the commit.
#[derive(Debug)]
pub struct AtomicDir {
    target: PathBuf,
    tmp: PathBuf,
    existing: Existing,
    committed: bool,
    created_parents: Vec<PathBuf>,
}

/// Checks that `target` may be (re)placed: absent, an empty directory, or `Replace` for a full one.
pub fn check_target(target: &Path, existing: Existing) -> io::Result<()> {
    match fs::symlink_metadata(target) {
        // Absent, or under a file (then creating its parents says so).
        Err(e) if matches!(e.kind(), io::ErrorKind::NotFound | io::ErrorKind::NotADirectory) => Ok(()),
        Err(e) => Err(with_path(target, "cannot inspect", e)),
        Ok(m) if !m.is_dir() => Err(io::Error::new(
            io::ErrorKind::AlreadyExists,
            format!("{}: exists and is not a directory", target.display()),
        )),
        Ok(_) => {
            let mut entries = fs::read_dir(target).map_err(|e| with_path(target, "cannot list", e))?;
            if entries.next().is_some() && existing == Existing::Refuse {
                Err(io::Error::new(
                    io::ErrorKind::AlreadyExists,
                    format!("{}: directory exists and is not empty (pass --force to replace it)", target.display()),
                ))
            } else {
                Ok(())
            }
        }
    }
}

impl AtomicDir {
    /// Starts building `target`: checks it, creates its missing parents and the temporary directory.
    /// Fails at once (writing nothing) if `target` exists and is not a directory, or is a non-empty
    /// directory and `existing` is [`Existing::Refuse`], or its parent cannot be written.
    pub fn create(target: &Path, existing: Existing) -> io::Result<Self> {
        check_target(target, existing)?;
        let created_parents = create_parents(target)?;
        remove_stale(target);
        let tmp = sibling(target, "partial")?;
        if let Err(e) = fs::create_dir(&tmp) {
            remove_created(&created_parents);
            return Err(with_path(target, "cannot create", e));
        }
        Ok(AtomicDir { target: target.to_path_buf(), tmp, existing, committed: false, created_parents })
    }

    /// The temporary directory to write into.
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// Where `name` goes inside the temporary directory.
    pub fn join(&self, name: &str) -> PathBuf {
        self.tmp.join(name)
    }

    /// The final location.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Renames the finished directory into place (replacing the old one when allowed) and returns the
    /// target path. The target is re-checked here, since something may have appeared meanwhile.
    pub fn commit(mut self) -> io::Result<PathBuf> {
        check_target(&self.target, self.existing)?;
        let mut old = None;
        if self.target.is_dir() {
            // Empty, or a full one we may replace: move it aside first, so the swap is two renames.
            let aside = sibling(&self.target, "old")?;
            fs::rename(&self.target, &aside).map_err(|e| with_path(&self.target, "cannot move aside", e))?;
            old = Some(aside);
        }
        if let Err(e) = fs::rename(&self.tmp, &self.target) {
            if let Some(aside) = &old {
                let _ = fs::rename(aside, &self.target);
            }
            return Err(with_path(&self.target, "cannot rename into place", e));
        }
        self.committed = true;
        sync_dir(parent_of(&self.target));
        if let Some(aside) = old {
            let _ = fs::remove_dir_all(aside);
        }
        Ok(self.target.clone())
    }
}

impl Drop for AtomicDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.tmp);
            remove_created(&self.created_parents);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> =
            fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    }

    #[test]
    fn file_is_replaced_whole_and_no_temporary_remains() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.bin");
        write_file(&p, b"first").unwrap();
        write_file(&p, b"second").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"second");
        assert_eq!(names(d.path()), ["a.bin"]);
    }

    #[test]
    fn failed_write_leaves_old_file_and_no_temporary() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.bin");
        write_file(&p, b"old").unwrap();
        let e = write_file_with(&p, |w| {
            w.write_all(b"half")?;
            Err(io::Error::other("disk full"))
        })
        .unwrap_err();
        assert!(e.to_string().contains("a.bin") && e.to_string().contains("disk full"), "{e}");
        assert_eq!(fs::read(&p).unwrap(), b"old");
        assert_eq!(names(d.path()), ["a.bin"]);
    }

    #[test]
    fn missing_parent_is_an_error_naming_the_path() {
        let d = tempfile::tempdir().unwrap();
        let e = write_file(&d.path().join("no/such/x"), b"1").unwrap_err();
        assert!(e.to_string().contains("no/such"), "{e}");
    }

    /// A fresh temporary directory and the path `name` inside it.
    fn temp_target(name: &str) -> (tempfile::TempDir, PathBuf) {
        let d = tempfile::tempdir().unwrap();
        let target = d.path().join(name);
        (d, target)
    }

    /// `target` claimed with `existing`, holding one file `name` (its own name as content).
    fn staged(target: &Path, existing: Existing, name: &str) -> AtomicDir {
        let dir = AtomicDir::create(target, existing).unwrap();
        write_file(&dir.join(name), name.as_bytes()).unwrap();
        dir
    }

    #[test]
    fn directory_appears_only_at_commit() {
        let (d, target) = temp_target("out");
        let dir = staged(&target, Existing::Refuse, "x.txt");
        assert!(!target.exists());
        assert_eq!(dir.commit().unwrap(), target);
        assert_eq!(names(&target), ["x.txt"]);
        assert_eq!(names(d.path()), ["out"]);
    }

    #[test]
    fn dropped_directory_leaves_nothing() {
        let d = tempfile::tempdir().unwrap();
        drop(staged(&d.path().join("out"), Existing::Refuse, "x.txt"));
        assert!(names(d.path()).is_empty());
    }

    #[test]
    fn non_empty_target_refused_unless_replace() {
        let (d, target) = temp_target("out");
        fs::create_dir(&target).unwrap();
        // An empty directory may be filled.
        staged(&target, Existing::Refuse, "a").commit().unwrap();
        let e = AtomicDir::create(&target, Existing::Refuse).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::AlreadyExists);
        assert!(e.to_string().contains("not empty"), "{e}");
        staged(&target, Existing::Replace, "b").commit().unwrap();
        assert_eq!(names(&target), ["b"]);
        assert_eq!(names(d.path()), ["out"]);
    }

    #[test]
    fn target_that_is_a_file_is_refused() {
        let (_d, target) = temp_target("out");
        fs::write(&target, b"f").unwrap();
        for ex in [Existing::Refuse, Existing::Replace] {
            let e = AtomicDir::create(&target, ex).unwrap_err();
            assert!(e.to_string().contains("not a directory"), "{e}");
        }
    }

    #[test]
    fn missing_parents_are_created_and_removed_again_without_commit() {
        let (d, target) = temp_target("a/b/out");
        {
            let _dir = staged(&target, Existing::Refuse, "x");
            assert!(d.path().join("a/b").is_dir());
        }
        assert!(names(d.path()).is_empty(), "{:?}", names(d.path()));
        let dir = AtomicDir::create(&target, Existing::Refuse).unwrap();
        dir.commit().unwrap();
        assert!(target.is_dir());
    }

    #[test]
    fn a_parent_that_is_a_file_is_named_in_the_error() {
        let d = tempfile::tempdir().unwrap();
        fs::write(d.path().join("f"), b"f").unwrap();
        let target = d.path().join("f/out");
        let e = AtomicDir::create(&target, Existing::Refuse).unwrap_err();
        assert!(e.to_string().contains("f/out") && e.to_string().contains("not a directory"), "{e}");
        let e = OutputFile::create(&target, Existing::Replace).unwrap_err();
        assert!(e.to_string().contains("f/out"), "{e}");
        assert_eq!(names(d.path()), ["f"]);
    }

    #[test]
    fn leftovers_of_dead_processes_are_removed_and_live_ones_kept() {
        let (d, target) = temp_target("out");
        // PID 0 is never a user process: its leftovers count as dead. Our own PID is alive.
        let dead = d.path().join(".out.partial-0-7");
        let dead_file = d.path().join(".out.tmp-0-1");
        let live = d.path().join(format!(".out.partial-{}-99", std::process::id()));
        let other = d.path().join(".outer.partial-0-1");
        for p in [&dead, &live, &other] {
            fs::create_dir(p).unwrap();
        }
        fs::write(&dead_file, b"half").unwrap();
        let dir = AtomicDir::create(&target, Existing::Refuse).unwrap();
        dir.commit().unwrap();
        let left = names(d.path());
        assert!(!left.contains(&".out.partial-0-7".to_string()) && !left.contains(&".out.tmp-0-1".to_string()));
        assert!(left.contains(&format!(".out.partial-{}-99", std::process::id())), "{left:?}");
        assert!(left.contains(&".outer.partial-0-1".to_string()), "{left:?}");
    }

    #[test]
    fn an_old_directory_caught_between_the_renames_is_restored() {
        let (d, target) = temp_target("out");
        let aside = d.path().join(".out.old-0-3");
        fs::create_dir(&aside).unwrap();
        fs::write(aside.join("kept"), b"k").unwrap();
        remove_stale(&target);
        assert_eq!(names(&target), ["kept"]);
        assert_eq!(names(d.path()), ["out"]);
    }

    #[test]
    fn output_file_refuses_an_existing_file_unless_replace_and_leaves_nothing_when_dropped() {
        let (d, target) = temp_target("new/rec.txt");
        drop(OutputFile::create(&target, Existing::Refuse).unwrap());
        assert!(names(d.path()).is_empty());
        OutputFile::create(&target, Existing::Refuse).unwrap().commit_with(|w| w.write_all(b"one")).unwrap();
        let e = OutputFile::create(&target, Existing::Refuse).unwrap_err();
        assert!(e.to_string().contains("--force"), "{e}");
        OutputFile::create(&target, Existing::Replace).unwrap().commit_with(|w| w.write_all(b"two")).unwrap();
        assert_eq!(fs::read(&target).unwrap(), b"two");
        assert_eq!(names(&d.path().join("new")), ["rec.txt"]);
        let e = OutputFile::create(d.path(), Existing::Replace).unwrap_err();
        assert!(e.to_string().contains("is a directory"), "{e}");
    }
}
