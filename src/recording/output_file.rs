//! The recording's file on disk, and the rules that keep robofish from ever destroying what is
//! not its own:
//!
//! - a recording is written only to a **regular file that this run creates** (`O_EXCL`): a path
//!   that already holds something is refused (a device such as `/dev/null`, a FIFO, a socket, a
//!   directory or a symbolic link always; an existing recording unless `--force`, which removes
//!   that regular file and creates a new one);
//! - the file is **locked** (`flock`, exclusive) for the whole run, so a second run on the same
//!   path is refused at its start instead of interleaving its bytes into the first one's;
//! - its **identity** (device and inode) is kept, and the end-of-run compaction replaces the path
//!   only while it still is that very file;
//! - the compaction's temporary file has a short name of its own
//!   ([`TEMP_PREFIX`]`<pid>-<n>`[`TEMP_SUFFIX`]) in the same directory, so a 255-byte recording
//!   name still compacts, and a temporary file left by a killed run can be recognised (its
//!   process is gone) and removed by the next run there.

use std::fs::File;
use std::os::unix::fs::{MetadataExt, OpenOptionsExt};
use std::path::{Path, PathBuf};

/// How a run may treat a path that already holds a file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Existing {
    /// Refuse it (the default): nothing is ever overwritten by accident.
    Refuse,
    /// `--force`: a regular file there (not in use by another run) is removed and a new one made.
    Replace,
}

impl Existing {
    /// What a command's `--force` asks: replace, or (without it) refuse.
    pub fn forced(force: bool) -> Self {
        if force { Self::Replace } else { Self::Refuse }
    }
}

/// Why a recording cannot be written at a path, as the user is told.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PathRefused {
    #[error("{} already exists; give another name, or add --force to overwrite it", .0.display())]
    Exists(PathBuf),
    #[error(
        "{} is {kind}, not a regular file: a recording is only ever written to a regular file \
         that robofish creates (--no-record records nothing; --connect streams to a viewer)",
        path.display()
    )]
    NotRegular { path: PathBuf, kind: &'static str },
    #[error(
        "{}: it is a directory; give a file name ending in .rrd (or leave --record out for \
         a new one in logs/)",
        .0.display()
    )]
    Directory(PathBuf),
    #[error("{} is being written by another robofish run; give another name", .0.display())]
    InUse(PathBuf),
    #[error("cannot write the recording {}: {cause}", path.display())]
    Io { path: PathBuf, cause: String },
}

/// A file this run created, locked for as long as this value lives.
#[derive(Debug)]
pub struct OwnedFile {
    pub path: PathBuf,
    /// Kept open for the lock (a `flock` lives with its open file).
    file: File,
    device: u64,
    inode: u64,
}

/// Takes an exclusive lock on `file` without waiting; false if another process holds one.
fn try_lock(file: &File) -> std::io::Result<bool> {
    use std::os::fd::AsRawFd;
    // SAFETY: flock on a file descriptor this process owns and keeps open.
    let r = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
    if r == 0 {
        return Ok(true);
    }
    let e = std::io::Error::last_os_error();
    if e.raw_os_error() == Some(libc::EWOULDBLOCK) {
        Ok(false)
    } else {
        Err(e)
    }
}

/// Opens a new file at `path` (failing if anything is there), never following a symbolic link.
fn create_new(path: &Path) -> std::io::Result<File> {
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC)
        .mode(0o644)
        .open(path)
}

impl OwnedFile {
    /// Creates the recording file at `path` under the rules of this module.
    pub fn create(path: &Path, existing: Existing) -> Result<Self, PathRefused> {
        let io = |e: std::io::Error| PathRefused::Io {
            path: path.to_path_buf(),
            cause: e.to_string(),
        };
        match std::fs::symlink_metadata(path) {
            Ok(meta) if meta.file_type().is_dir() => {
                return Err(PathRefused::Directory(path.to_path_buf()));
            }
            Ok(meta) if !meta.file_type().is_file() => {
                return Err(PathRefused::NotRegular {
                    path: path.to_path_buf(),
                    kind: crate::platform::file_kind(meta.file_type()),
                });
            }
            Ok(_) if existing == Existing::Refuse => {
                return Err(PathRefused::Exists(path.to_path_buf()));
            }
            Ok(_) => {
                // --force: only a regular file that no other run holds is removed.
                let old = std::fs::OpenOptions::new()
                    .read(true)
                    .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC | libc::O_NONBLOCK)
                    .open(path)
                    .map_err(io)?;
                if !old.metadata().map_err(io)?.file_type().is_file() {
                    return Err(PathRefused::Exists(path.to_path_buf()));
                }
                if !try_lock(&old).map_err(io)? {
                    return Err(PathRefused::InUse(path.to_path_buf()));
                }
                std::fs::remove_file(path).map_err(io)?;
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(io(e)),
        }
        let file = create_new(path).map_err(|e| match e.kind() {
            // Another run created it between the look and the creation.
            std::io::ErrorKind::AlreadyExists => PathRefused::InUse(path.to_path_buf()),
            _ => io(e),
        })?;
        Self::own(path.to_path_buf(), file).map_err(io)
    }

    /// Creates `dir/stem.ext`, else `dir/stem-2.ext`, `-3`, ...: a new file whatever runs at the
    /// same time (two runs started within the same second each get their own).
    pub fn create_unique(dir: &Path, stem: &str, ext: &str) -> Result<Self, PathRefused> {
        let (path, file) =
            crate::config::write::create_new_file(dir, stem, ext).map_err(|e| PathRefused::Io {
                path: dir.join(format!("{stem}.{ext}")),
                cause: e.to_string(),
            })?;
        Self::own(path.clone(), file).map_err(|e| PathRefused::Io {
            path,
            cause: e.to_string(),
        })
    }

    fn own(path: PathBuf, file: File) -> std::io::Result<Self> {
        if !try_lock(&file)? {
            return Err(std::io::Error::other("locked by another process"));
        }
        let meta = file.metadata()?;
        Ok(Self {
            path,
            file,
            device: meta.dev(),
            inode: meta.ino(),
        })
    }

    /// The open file (for the first bytes that prove the disk takes them).
    pub fn file(&mut self) -> &mut File {
        &mut self.file
    }

    /// Whether `path` still is the file this run created (not removed, not replaced).
    pub fn still_ours(&self) -> bool {
        std::fs::symlink_metadata(&self.path).is_ok_and(|m| {
            m.file_type().is_file() && m.dev() == self.device && m.ino() == self.inode
        })
    }

    /// Replaces this file with `replacement` (a file written and synced beside it), and from
    /// then on owns the replacement. Refused, leaving both as they are and handing the
    /// replacement back, if the path no longer is this run's file.
    pub fn replace_with(&mut self, replacement: OwnedFile) -> Result<(), (String, OwnedFile)> {
        if !self.still_ours() {
            let why = format!(
                "{} is no longer the file this run created",
                self.path.display()
            );
            return Err((why, replacement));
        }
        // The replacement was created by this run, in the same directory, under a name of
        // its pattern: the rename touches only files of ours.
        if let Err(e) = std::fs::rename(&replacement.path, &self.path) {
            return Err((e.to_string(), replacement));
        }
        if let Some(dir) = self.path.parent().filter(|d| !d.as_os_str().is_empty())
            && let Ok(d) = File::open(dir)
        {
            let _ = d.sync_all();
        }
        self.file = replacement.file;
        self.device = replacement.device;
        self.inode = replacement.inode;
        Ok(())
    }

    /// Removes this file: only while it still is the one this run created.
    pub fn remove(self) {
        if self.still_ours() {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

/// The start of a compaction's temporary file name.
pub const TEMP_PREFIX: &str = ".robofish-";
/// The end of a compaction's temporary file name.
pub const TEMP_SUFFIX: &str = ".compacting";

/// A new temporary file in `dir` for this process: short whatever the recording's name is.
pub fn create_temp(dir: &Path) -> Result<OwnedFile, PathRefused> {
    OwnedFile::create_unique(
        dir,
        &format!("{TEMP_PREFIX}{}", std::process::id()),
        &TEMP_SUFFIX[1..],
    )
}

/// The process id in a temporary file's name, if the name is one of [`create_temp`]'s.
fn temp_owner(name: &str) -> Option<i32> {
    let rest = name.strip_prefix(TEMP_PREFIX)?.strip_suffix(TEMP_SUFFIX)?;
    let pid = rest.split('-').next()?;
    pid.parse().ok()
}

/// Whether a process with this id runs (or exists under another user).
fn process_alive(pid: i32) -> bool {
    // SAFETY: signal 0 only checks that the process exists; nothing is sent.
    let r = unsafe { libc::kill(pid, 0) };
    r == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
}

/// What a directory holds of compactions that never finished.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Leftovers {
    /// Temporary files of runs that are gone (removable).
    pub stale: Vec<PathBuf>,
    /// Temporary files of a run that is still going (a compaction in progress).
    pub in_progress: Vec<PathBuf>,
}

/// The compaction temporary files in `dir`: regular files named as [`create_temp`] names them.
pub fn leftovers(dir: &Path) -> Leftovers {
    let mut found = Leftovers::default();
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    let Ok(entries) = std::fs::read_dir(dir) else {
        return found;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = name.to_str().and_then(temp_owner) else {
            continue;
        };
        if !entry.file_type().is_ok_and(|t| t.is_file()) {
            continue;
        }
        if process_alive(pid) {
            found.in_progress.push(entry.path());
        } else {
            found.stale.push(entry.path());
        }
    }
    found.stale.sort();
    found.in_progress.sort();
    found
}

/// Removes the stale temporary files in `dir` (of runs that are gone, not locked by anyone) and
/// returns what it removed.
pub fn remove_stale_leftovers(dir: &Path) -> Vec<PathBuf> {
    let mut removed = vec![];
    for path in leftovers(dir).stale {
        let Ok(file) = std::fs::OpenOptions::new()
            .read(true)
            .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC | libc::O_NONBLOCK)
            .open(&path)
        else {
            continue;
        };
        if file.metadata().is_ok_and(|m| m.file_type().is_file())
            && try_lock(&file).unwrap_or(false)
            && std::fs::remove_file(&path).is_ok()
        {
            removed.push(path);
        }
    }
    removed
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("robofish-owned-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn an_existing_file_is_refused_and_replaced_only_with_force() {
        let d = dir("existing");
        let p = d.join("run.rrd");
        std::fs::write(&p, b"earlier").unwrap();
        assert_eq!(
            OwnedFile::create(&p, Existing::Refuse).unwrap_err(),
            PathRefused::Exists(p.clone())
        );
        assert_eq!(std::fs::read(&p).unwrap(), b"earlier");
        let owned = OwnedFile::create(&p, Existing::Replace).unwrap();
        assert!(owned.still_ours());
        assert_eq!(std::fs::read(&p).unwrap(), b"");
        // While this run holds it, another --force run is refused.
        assert_eq!(
            OwnedFile::create(&p, Existing::Replace).unwrap_err(),
            PathRefused::InUse(p.clone())
        );
    }

    #[test]
    fn symlinks_fifos_and_directories_are_never_written() {
        let d = dir("special");
        let target = d.join("target");
        std::fs::write(&target, b"keep").unwrap();
        let link = d.join("link.rrd");
        std::os::unix::fs::symlink(&target, &link).unwrap();
        let fifo = d.join("fifo.rrd");
        let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        // SAFETY: a path this test owns.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0);
        for (path, kind) in [(&link, "a symbolic link"), (&fifo, "a FIFO (named pipe)")] {
            for existing in [Existing::Refuse, Existing::Replace] {
                match OwnedFile::create(path, existing) {
                    Err(PathRefused::NotRegular { kind: k, .. }) => assert_eq!(k, kind),
                    other => panic!("{path:?}: {other:?}"),
                }
            }
        }
        assert_eq!(
            OwnedFile::create(&d, Existing::Replace).unwrap_err(),
            PathRefused::Directory(d.clone())
        );
        assert_eq!(std::fs::read(&target).unwrap(), b"keep");
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
    }

    #[test]
    fn unique_names_never_collide_and_temporaries_are_short_and_recognised() {
        let d = dir("unique");
        let a = OwnedFile::create_unique(&d, "20261217-000000-sim", "rrd").unwrap();
        let b = OwnedFile::create_unique(&d, "20261217-000000-sim", "rrd").unwrap();
        assert_ne!(a.path, b.path);
        assert!(b.path.ends_with("20261217-000000-sim-2.rrd"));
        let t = create_temp(&d).unwrap();
        let name = t.path.file_name().unwrap().to_str().unwrap().to_string();
        assert!(name.len() < 40, "{name}");
        assert_eq!(temp_owner(&name), Some(std::process::id() as i32));
        // This process is alive: its temporary file is in progress, never removed.
        assert_eq!(leftovers(&d).in_progress, vec![t.path.clone()]);
        assert!(remove_stale_leftovers(&d).is_empty());
        // A dead process's one is stale and goes.
        let stale = d.join(format!("{TEMP_PREFIX}{}-1{TEMP_SUFFIX}", i32::MAX - 1));
        std::fs::write(&stale, b"partial").unwrap();
        assert_eq!(leftovers(&d).stale, vec![stale.clone()]);
        assert_eq!(remove_stale_leftovers(&d), vec![stale.clone()]);
        assert!(!stale.exists());
    }

    #[test]
    fn a_replaced_path_is_not_ours_any_more() {
        let d = dir("replaced");
        let p = d.join("run.rrd");
        let mut owned = OwnedFile::create(&p, Existing::Refuse).unwrap();
        std::fs::remove_file(&p).unwrap();
        std::fs::write(&p, b"someone else's").unwrap();
        assert!(!owned.still_ours());
        let temp = create_temp(&d).unwrap();
        assert!(owned.replace_with(temp).is_err());
        assert_eq!(std::fs::read(&p).unwrap(), b"someone else's");
    }
}
