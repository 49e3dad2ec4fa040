//! Write-then-rename, so that nothing rph writes is ever seen half-written.
//!
//! A file is written to a temporary name in the same directory (same file system, so the rename is
//! atomic), flushed to disk, then renamed over the target. A directory of outputs is built under a
//! temporary name beside the target and renamed into place by [`AtomicDir::commit`]; dropping an
//! uncommitted [`AtomicDir`] removes the temporary directory. Errors name the path.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Adds the path to an I/O error's message, keeping its kind.
pub(crate) fn with_path(path: &Path, what: &str, e: io::Error) -> io::Error {
    io::Error::new(e.kind(), format!("{}: {what}: {e}", path.display()))
}

/// A fresh hidden name beside `target`: `.NAME.TAG-PID-N`.
fn sibling(target: &Path, tag: &str) -> io::Result<PathBuf> {
    let name = target
        .file_name()
        .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, format!("{}: not a file name", target.display())))?;
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let tmp = format!(".{}.{tag}-{}-{n}", name.to_string_lossy(), std::process::id());
    Ok(target.with_file_name(tmp))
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

/// Writes `path` atomically: `write` fills a buffered temporary file beside it, which is then synced
/// and renamed over `path`. On any error the temporary file is removed and `path` is untouched.
pub fn write_file_with(path: &Path, write: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>) -> io::Result<()> {
    let tmp = sibling(path, "tmp")?;
    let result = (|| {
        let file = File::create_new(&tmp).map_err(|e| with_path(&tmp, "cannot create", e))?;
        let mut w = BufWriter::new(file);
        write(&mut w).map_err(|e| with_path(path, "cannot write", e))?;
        let file = w.into_inner().map_err(|e| with_path(path, "cannot write", e.into_error()))?;
        file.sync_all().map_err(|e| with_path(path, "cannot sync", e))?;
        drop(file);
        fs::rename(&tmp, path).map_err(|e| with_path(path, "cannot rename into place", e))
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    } else {
        sync_dir(parent_of(path));
    }
    result
}

/// Writes `bytes` to `path` atomically (see [`write_file_with`]).
pub fn write_file(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_file_with(path, |w| w.write_all(bytes))
}

/// What [`AtomicDir::create`] does when the target directory already exists with content.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Existing {
    /// Refuse (the default): an existing non-empty directory is an error, nothing is written.
    #[default]
    Refuse,
    /// Replace the old directory as a whole at commit time.
    Replace,
}

/// A directory built under a temporary name and renamed into place by [`AtomicDir::commit`].
///
/// Readers see either the old state (nothing, or the replaced directory) or the complete new one.
#[derive(Debug)]
pub struct AtomicDir {
    target: PathBuf,
    tmp: PathBuf,
    existing: Existing,
    committed: bool,
}

/// Checks that `target` may be (re)placed: absent, an empty directory, or `Replace` for a full one.
/// Commands call it before long work, so that a refusal comes at once rather than at the end.
pub fn check_target(target: &Path, existing: Existing) -> io::Result<()> {
    match fs::symlink_metadata(target) {
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(()),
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
    /// Starts building `target`. Fails at once (writing nothing) if `target` exists and is not a
    /// directory, or is a non-empty directory and `existing` is [`Existing::Refuse`].
    pub fn create(target: &Path, existing: Existing) -> io::Result<Self> {
        check_target(target, existing)?;
        let tmp = sibling(target, "partial")?;
        fs::create_dir(&tmp).map_err(|e| with_path(&tmp, "cannot create directory", e))?;
        Ok(AtomicDir { target: target.to_path_buf(), tmp, existing, committed: false })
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

    #[test]
    fn directory_appears_only_at_commit() {
        let d = tempfile::tempdir().unwrap();
        let target = d.path().join("out");
        let dir = AtomicDir::create(&target, Existing::Refuse).unwrap();
        write_file(&dir.join("x.txt"), b"x").unwrap();
        assert!(!target.exists());
        assert_eq!(dir.commit().unwrap(), target);
        assert_eq!(names(&target), ["x.txt"]);
        assert_eq!(names(d.path()), ["out"]);
    }

    #[test]
    fn dropped_directory_leaves_nothing() {
        let d = tempfile::tempdir().unwrap();
        {
            let dir = AtomicDir::create(&d.path().join("out"), Existing::Refuse).unwrap();
            write_file(&dir.join("x.txt"), b"x").unwrap();
        }
        assert!(names(d.path()).is_empty());
    }

    #[test]
    fn non_empty_target_refused_unless_replace() {
        let d = tempfile::tempdir().unwrap();
        let target = d.path().join("out");
        fs::create_dir(&target).unwrap();
        // An empty directory may be filled.
        let dir = AtomicDir::create(&target, Existing::Refuse).unwrap();
        write_file(&dir.join("a"), b"a").unwrap();
        dir.commit().unwrap();
        let e = AtomicDir::create(&target, Existing::Refuse).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::AlreadyExists);
        assert!(e.to_string().contains("not empty"), "{e}");
        let dir = AtomicDir::create(&target, Existing::Replace).unwrap();
        write_file(&dir.join("b"), b"b").unwrap();
        dir.commit().unwrap();
        assert_eq!(names(&target), ["b"]);
        assert_eq!(names(d.path()), ["out"]);
    }

    #[test]
    fn target_that_is_a_file_is_refused() {
        let d = tempfile::tempdir().unwrap();
        let target = d.path().join("out");
        fs::write(&target, b"f").unwrap();
        for ex in [Existing::Refuse, Existing::Replace] {
            let e = AtomicDir::create(&target, ex).unwrap_err();
            assert!(e.to_string().contains("not a directory"), "{e}");
        }
    }
}
