//! Atomic file replacement: write a temporary file next to the target, make it durable,
//! then rename it over the target.
//!
//! A reader of the target sees either the old file or the complete new one, never a
//! partial write, and an interrupted run (error, panic, Ctrl-C between writes) leaves the
//! old file in place. The temporary file lives in the target's directory so that the
//! final rename does not cross file systems; it is removed when an [`AtomicFile`] is
//! dropped without [`AtomicFile::commit`].
//!
//! A target that is a symbolic link is resolved first: the file it points to is replaced,
//! and the link stays. A target that exists and is not a regular file (a device such as
//! `/dev/null`, a FIFO) cannot be replaced by renaming without destroying it, so it is
//! written through instead: no temporary file, and [`AtomicFile::commit`] only flushes.

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::OutputError;

/// Writes `bytes` to `path` atomically (see the [module docs](self)).
///
/// ```
/// # let dir = std::env::temp_dir();
/// let path = dir.join("cablespace-doc-write-atomic.txt");
/// cablespace_output::atomic::write_atomic(&path, b"hello\n").unwrap();
/// assert_eq!(std::fs::read(&path).unwrap(), b"hello\n");
/// # std::fs::remove_file(&path).unwrap();
/// ```
pub fn write_atomic(path: impl AsRef<Path>, bytes: &[u8]) -> Result<(), OutputError> {
    let mut file = AtomicFile::create(path)?;
    file.write_all(bytes)
        .map_err(|e| OutputError::io("write", &file.target, e))?;
    file.commit()
}

/// A file being written that replaces its target only on [`commit`](Self::commit).
///
/// Writes go through a [`BufWriter`] to a temporary file in the target's directory.
/// `commit` flushes, fsyncs, and renames the temporary file over the target (then fsyncs
/// the directory where the platform allows). Dropping an `AtomicFile` without committing
/// removes the temporary file and leaves the target untouched.
///
/// The [`Write`] and [`Seek`] implementations return plain [`io::Error`]s; wrap them with
/// [`AtomicFile::error`] to get an [`OutputError`] naming the target.
#[derive(Debug)]
pub struct AtomicFile {
    target: PathBuf,
    temp: PathBuf,
    writer: Option<BufWriter<File>>,
    committed: bool,
    /// Written through (the target is a device or a FIFO): no temporary file, no rename.
    direct: bool,
}

/// The file a write to `path` must replace: `path` itself, or for a symbolic link the file
/// it points to (followed link by link, relative links against the link's directory).
fn resolve(path: &Path) -> PathBuf {
    let mut target = path.to_path_buf();
    for _ in 0..40 {
        match fs::symlink_metadata(&target) {
            Ok(m) if m.file_type().is_symlink() => match fs::read_link(&target) {
                Ok(link) => {
                    target = match target.parent() {
                        Some(d) if link.is_relative() => d.join(link),
                        _ => link,
                    };
                }
                Err(_) => break,
            },
            _ => break,
        }
    }
    target
}

/// Distinguishes temporary files of one process (together with the process id).
static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

impl AtomicFile {
    /// Creates a temporary file for writing `path`.
    ///
    /// Fails (naming `path`) if `path` has no file name or its directory does not exist or
    /// is not writable. The target itself is neither read nor touched (a device or FIFO is
    /// opened for writing: see the [module docs](self)).
    pub fn create(path: impl AsRef<Path>) -> Result<Self, OutputError> {
        // What the path names, links followed by the kernel: a device or FIFO (also through
        // /dev/stdout's /proc links) is written through as it is named.
        if let Ok(m) = fs::metadata(path.as_ref())
            && !m.is_file()
            && !m.is_dir()
        {
            let target = path.as_ref().to_path_buf();
            let file = OpenOptions::new()
                .write(true)
                .open(&target)
                .map_err(|e| OutputError::io("open", &target, e))?;
            return Ok(AtomicFile {
                temp: target.clone(),
                target,
                writer: Some(BufWriter::with_capacity(1 << 16, file)),
                committed: false,
                direct: true,
            });
        }
        let target = resolve(path.as_ref());
        if fs::symlink_metadata(&target).is_ok_and(|m| m.file_type().is_symlink()) {
            return Err(OutputError::io(
                "create",
                path.as_ref(),
                io::Error::other("too many levels of symbolic links"),
            ));
        }
        let Some(name) = target.file_name() else {
            return Err(OutputError::io(
                "create",
                &target,
                io::Error::new(io::ErrorKind::InvalidInput, "the path has no file name"),
            ));
        };
        if target.is_dir() {
            return Err(OutputError::io(
                "create",
                &target,
                io::Error::other("it is a directory"),
            ));
        }
        let dir = match target.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let name = name.to_string_lossy();
        let pid = std::process::id();
        let mut last_err = None;
        for _ in 0..64 {
            let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
            let temp = dir.join(format!(".{name}.{pid}.{n}.tmp"));
            match OpenOptions::new().write(true).create_new(true).open(&temp) {
                Ok(file) => {
                    return Ok(AtomicFile {
                        target,
                        temp,
                        writer: Some(BufWriter::with_capacity(1 << 16, file)),
                        committed: false,
                        direct: false,
                    });
                }
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => last_err = Some(e),
                Err(e) => return Err(OutputError::io("create", &target, e)),
            }
        }
        Err(OutputError::io(
            "create",
            &target,
            last_err.unwrap_or_else(|| io::Error::other("no free temporary file name")),
        ))
    }

    /// The target path (the file that [`commit`](Self::commit) replaces).
    pub fn path(&self) -> &Path {
        &self.target
    }

    /// The temporary file being written (the target itself when it is written through).
    pub fn temp_path(&self) -> &Path {
        &self.temp
    }

    /// Wraps an I/O error of a write to this file into an [`OutputError`] naming the
    /// target.
    pub fn error(&self, source: io::Error) -> OutputError {
        OutputError::io("write", &self.target, source)
    }

    /// Flushes, fsyncs and renames the temporary file over the target.
    ///
    /// On error the temporary file is removed and the target keeps its old content.
    pub fn commit(mut self) -> Result<(), OutputError> {
        let writer = self.writer.take().expect("writer present until commit");
        let file = writer
            .into_inner()
            .map_err(|e| OutputError::io("write", &self.target, e.into_error()))?;
        if self.direct {
            self.committed = true;
            return Ok(());
        }
        file.sync_all()
            .map_err(|e| OutputError::io("sync", &self.target, e))?;
        drop(file);
        fs::rename(&self.temp, &self.target)
            .map_err(|e| OutputError::io("rename into place", &self.target, e))?;
        self.committed = true;
        sync_parent_dir(&self.target);
        Ok(())
    }

    fn writer(&mut self) -> &mut BufWriter<File> {
        self.writer.as_mut().expect("writer present until commit")
    }
}

/// Makes the rename durable where directories can be fsynced; failures are ignored (the
/// data itself is already synced, and some file systems refuse this).
fn sync_parent_dir(target: &Path) {
    #[cfg(unix)]
    {
        let dir = match target.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        if let Ok(d) = File::open(dir) {
            let _ = d.sync_all();
        }
    }
    #[cfg(not(unix))]
    let _ = target;
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.writer().write(buf)
    }

    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        self.writer().write_all(buf)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.writer().flush()
    }
}

impl Seek for AtomicFile {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        self.writer().seek(pos)
    }

    fn stream_position(&mut self) -> io::Result<u64> {
        self.writer().stream_position()
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if !self.committed && !self.direct {
            drop(self.writer.take());
            let _ = fs::remove_file(&self.temp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temps_in(dir: &Path) -> Vec<String> {
        fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".tmp"))
            .collect()
    }

    #[cfg(unix)]
    #[test]
    fn symlinks_and_devices_are_written_through_not_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let real = dir.path().join("real.csv");
        fs::write(&real, "old\n").unwrap();
        let link = dir.path().join("link.csv");
        std::os::unix::fs::symlink("real.csv", &link).unwrap();
        write_atomic(&link, b"new\n").unwrap();
        assert!(
            fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(fs::read(&real).unwrap(), b"new\n");
        // A dangling link: the file it names is created.
        let dangling = dir.path().join("dangling.csv");
        std::os::unix::fs::symlink("made.csv", &dangling).unwrap();
        write_atomic(&dangling, b"made\n").unwrap();
        assert_eq!(fs::read(dir.path().join("made.csv")).unwrap(), b"made\n");
        // A FIFO (as a device would be) stays one, and its reader gets the bytes.
        let fifo = dir.path().join("fifo");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if made.is_ok_and(|s| s.success()) {
            // Through a channel: a FIFO replaced instead of written through would leave the
            // reader's open() blocked for ever; the timeout fails the test instead.
            let (tx, rx) = std::sync::mpsc::channel();
            {
                let fifo = fifo.clone();
                std::thread::spawn(move || tx.send(fs::read(fifo).unwrap()));
            }
            write_atomic(&fifo, b"through\n").unwrap();
            let got = rx
                .recv_timeout(std::time::Duration::from_secs(60))
                .expect("the FIFO was written through");
            assert_eq!(got, b"through\n");
            use std::os::unix::fs::FileTypeExt;
            assert!(fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo());
        } else {
            panic!("mkfifo is needed for this test");
        }
        assert!(temps_in(dir.path()).is_empty());
    }

    #[test]
    fn write_atomic_creates_and_replaces() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.txt");
        write_atomic(&path, b"one").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"one");
        write_atomic(&path, b"two, longer").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"two, longer");
        assert!(temps_in(dir.path()).is_empty());
    }

    #[test]
    fn target_replaced_only_on_commit() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("b.csv");
        fs::write(&path, "old").unwrap();
        let mut f = AtomicFile::create(&path).unwrap();
        assert_eq!(f.path(), path);
        assert_eq!(f.temp_path().parent(), Some(dir.path()));
        f.write_all(b"new content").unwrap();
        f.flush().unwrap();
        assert_eq!(fs::read_to_string(&path).unwrap(), "old");
        assert_eq!(temps_in(dir.path()).len(), 1);
        f.commit().unwrap();
        assert_eq!(fs::read_to_string(&path).unwrap(), "new content");
        assert!(temps_in(dir.path()).is_empty());
    }

    #[test]
    fn drop_without_commit_removes_temp_and_keeps_target() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.csv");
        fs::write(&path, "old").unwrap();
        {
            let mut f = AtomicFile::create(&path).unwrap();
            f.write_all(&[b'x'; 100_000]).unwrap();
        }
        assert_eq!(fs::read_to_string(&path).unwrap(), "old");
        assert!(temps_in(dir.path()).is_empty());
        // And without a previous target, nothing appears.
        let fresh = dir.path().join("fresh.csv");
        drop(AtomicFile::create(&fresh).unwrap());
        assert!(!fresh.exists());
        assert!(temps_in(dir.path()).is_empty());
    }

    #[test]
    fn seek_and_overwrite() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("d.bin");
        let mut f = AtomicFile::create(&path).unwrap();
        f.write_all(b"hello world").unwrap();
        f.seek(SeekFrom::Start(0)).unwrap();
        f.write_all(b"J").unwrap();
        f.seek(SeekFrom::End(0)).unwrap();
        f.write_all(b"!").unwrap();
        f.commit().unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"Jello world!");
    }

    #[test]
    fn error_names_the_path_for_a_missing_dir() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("no-such-dir").join("e.csv");
        let err = write_atomic(&path, b"x").unwrap_err();
        assert_eq!(err.path(), path);
        let msg = err.to_string();
        assert!(msg.contains(&path.display().to_string()), "{msg}");
        assert!(matches!(
            err,
            OutputError::Io {
                action: "create",
                ..
            }
        ));
    }

    #[cfg(unix)]
    #[test]
    fn error_names_the_path_for_an_unwritable_dir() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let ro = dir.path().join("ro");
        fs::create_dir(&ro).unwrap();
        fs::set_permissions(&ro, fs::Permissions::from_mode(0o555)).unwrap();
        let path = ro.join("f.csv");
        let result = write_atomic(&path, b"x");
        fs::set_permissions(&ro, fs::Permissions::from_mode(0o755)).unwrap();
        match result {
            // Running as root: permissions are not enforced.
            Ok(()) => assert!(path.exists()),
            Err(err) => {
                assert_eq!(err.path(), path);
                assert!(err.to_string().contains(&path.display().to_string()));
                assert!(temps_in(&ro).is_empty());
            }
        }
    }

    /// An error path that root meets too: the target's parent is a regular file.
    #[test]
    fn error_names_the_path_when_the_parent_is_a_file() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("plain");
        fs::write(&file, "x").unwrap();
        let path = file.join("f.csv");
        let err = write_atomic(&path, b"x").unwrap_err();
        assert_eq!(err.path(), path);
        assert!(
            err.to_string().contains(&path.display().to_string()),
            "{err}"
        );
        assert_eq!(fs::read_to_string(&file).unwrap(), "x");
        assert!(temps_in(dir.path()).is_empty());
    }

    #[test]
    fn path_without_file_name_is_an_error() {
        let err = AtomicFile::create("/").unwrap_err();
        assert!(err.to_string().contains("no file name"), "{err}");
    }

    #[test]
    fn relative_path_in_current_dir() {
        // A bare file name has an empty parent: the temp goes to ".".
        let f = AtomicFile::create("cablespace-output-relative-test.tmpfile").unwrap();
        assert_eq!(f.temp_path().parent(), Some(Path::new(".")));
        drop(f);
        assert!(!Path::new("cablespace-output-relative-test.tmpfile").exists());
    }
}
