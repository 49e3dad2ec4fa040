//! Bounded reads: no file rph reads may decide on its own how much memory is allocated.
//!
//! Every reader of outside files reads through [`read_capped`] with the most bytes its format can hold
//! for the run at hand (a TOML manifest: a megabyte; a layer PNG: what a PNG of the optics' size can
//! take), or through [`read_sized`] when a fixed-size header says how long the file must be: the header
//! is read and checked first, then exactly that many bytes. A device such as `/dev/zero` or a file that
//! grows while it is read stops at the cap instead of exhausting memory.

use std::fs::File;
use std::io::{self, Read};
use std::path::Path;

/// The most bytes of a TOML or JSON manifest (an optics configuration, `mpi.toml`, `holo.json`).
pub const MAX_TEXT_BYTES: u64 = 4 << 20;

/// Why a bounded read failed; names the file.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file could not be opened or read.
    #[error("{path}: cannot read: {error}")]
    Io {
        /// The file.
        path: String,
        /// The cause (in the message, not as a source: the message already says it).
        error: io::Error,
    },
    /// The file holds more bytes than its format allows here.
    #[error("{path}: more than {cap} bytes, the most {what} can hold")]
    TooLarge {
        /// The file.
        path: String,
        /// The bound.
        cap: u64,
        /// What the file should be, with its article ("an optics configuration").
        what: String,
    },
    /// The header says how long the file is, and it is not that long.
    #[error("{path}: {problem}")]
    Length {
        /// The file.
        path: String,
        /// What is wrong.
        problem: String,
    },
}

impl ReadError {
    /// The message without the leading path, for errors that name the file themselves.
    pub fn problem(&self) -> String {
        match self {
            ReadError::Io { error, .. } => format!("cannot read: {error}"),
            ReadError::TooLarge { cap, what, .. } => format!("more than {cap} bytes, the most {what} can hold"),
            ReadError::Length { problem, .. } => problem.clone(),
        }
    }
}

fn open(path: &Path) -> Result<File, ReadError> {
    let io_err = |error| ReadError::Io { path: path.display().to_string(), error };
    let file = File::open(path).map_err(io_err)?;
    let meta = file.metadata().map_err(io_err)?;
    if meta.is_dir() {
        return Err(io_err(io::Error::new(io::ErrorKind::IsADirectory, "is a directory, expected a file")));
    }
    Ok(file)
}

/// Reads the whole file at `path`, refusing one of more than `cap` bytes; `what` names the format in
/// the error ("an optics configuration").
pub fn read_capped(path: &Path, cap: u64, what: &str) -> Result<Vec<u8>, ReadError> {
    let file = open(path)?;
    let mut bytes = Vec::new();
    file.take(cap.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|error| ReadError::Io { path: path.display().to_string(), error })?;
    if bytes.len() as u64 > cap {
        return Err(ReadError::TooLarge { path: path.display().to_string(), cap, what: what.to_string() });
    }
    Ok(bytes)
}

/// [`read_capped`] for UTF-8 text.
pub fn read_text_capped(path: &Path, cap: u64, what: &str) -> Result<String, ReadError> {
    let bytes = read_capped(path, cap, what)?;
    String::from_utf8(bytes).map_err(|e| ReadError::Length {
        path: path.display().to_string(),
        problem: format!("not UTF-8 text (invalid byte at offset {}), expected {what}", e.utf8_error().valid_up_to()),
    })
}

/// Reads a file whose fixed-size header gives its total length: the first `header_len` bytes (or the
/// whole file if shorter) go to `total_len`, which checks them and returns the file's length in bytes
/// (or the format's error, whose message becomes the problem); the file is then read to exactly that
/// length, refusing more than `cap`.
pub fn read_sized<E: std::fmt::Display>(
    path: &Path,
    header_len: usize,
    cap: u64,
    what: &str,
    total_len: impl FnOnce(&[u8]) -> Result<u64, E>,
) -> Result<Vec<u8>, ReadError> {
    let name = || path.display().to_string();
    let io_err = |error| ReadError::Io { path: name(), error };
    let mut file = open(path)?;
    let mut bytes = Vec::with_capacity(header_len);
    (&mut file).take(header_len as u64).read_to_end(&mut bytes).map_err(io_err)?;
    let total = total_len(&bytes).map_err(|e| ReadError::Length { path: name(), problem: e.to_string() })?;
    if total > cap {
        return Err(ReadError::TooLarge { path: name(), cap, what: format!("{what} (its header says {total} bytes)") });
    }
    if total < bytes.len() as u64 {
        return Err(ReadError::Length {
            path: name(),
            problem: format!("its header says {total} bytes, expected more"),
        });
    }
    // A regular file's length is known: refuse a short or long one before allocating its body.
    if let Ok(meta) = file.metadata()
        && meta.is_file()
        && meta.len() != total
    {
        return Err(ReadError::Length {
            path: name(),
            problem: format!("is {} bytes, its header says {total} (truncated, or trailing bytes)", meta.len()),
        });
    }
    bytes.reserve_exact((total as usize).saturating_sub(bytes.len()));
    file.take(total - bytes.len() as u64 + 1).read_to_end(&mut bytes).map_err(io_err)?;
    if bytes.len() as u64 != total {
        return Err(ReadError::Length {
            path: name(),
            problem: format!("is {} bytes, its header says {total} (truncated, or trailing bytes)", bytes.len()),
        });
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_device_that_never_ends_stops_at_the_cap() {
        let zero = Path::new("/dev/zero");
        if !zero.exists() {
            return;
        }
        let e = read_capped(zero, 1000, "a test file").unwrap_err();
        assert!(e.to_string().contains("/dev/zero: more than 1000 bytes, the most a test file can hold"), "{e}");
        let e = read_sized(zero, 8, 1 << 20, "a test file", |h| if h == [0u8; 8] { Err("bad magic") } else { Ok(8) })
            .unwrap_err();
        assert!(e.to_string().contains("bad magic"), "{e}");
    }

    #[test]
    fn sized_reads_check_the_header_length_against_the_file() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("f");
        std::fs::write(&p, [4u8, 1, 2, 3]).unwrap();
        let len_from_first = |h: &[u8]| Ok::<u64, String>(h[0] as u64);
        assert_eq!(read_sized(&p, 1, 100, "x", len_from_first).unwrap(), [4, 1, 2, 3]);
        std::fs::write(&p, [9u8, 1, 2, 3]).unwrap();
        let e = read_sized(&p, 1, 100, "x", len_from_first).unwrap_err();
        assert!(e.to_string().contains("is 4 bytes, its header says 9"), "{e}");
        std::fs::write(&p, [200u8, 1]).unwrap();
        let e = read_sized(&p, 1, 100, "an x", len_from_first).unwrap_err();
        assert!(e.to_string().contains("the most an x (its header says 200 bytes) can hold"), "{e}");
        let e = read_capped(d.path(), 100, "x").unwrap_err();
        assert!(e.to_string().contains("is a directory"), "{e}");
    }
}
