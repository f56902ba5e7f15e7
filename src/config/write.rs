//! Writing an operator's file without ever replacing one: a session's recorded profile gets a
//! name of its own even when two are saved within the same second.

use std::fs::File;
use std::path::{Path, PathBuf};

/// Creates `dir/stem.ext`, or `dir/stem-2.ext`, ... whichever does not exist yet (never
/// overwriting a file), and writes `bytes` to it.
pub fn write_new_file(dir: &Path, stem: &str, ext: &str, bytes: &[u8]) -> std::io::Result<PathBuf> {
    use std::io::Write as _;
    let (path, mut file) = create_new_file(dir, stem, ext)?;
    file.write_all(bytes)?;
    Ok(path)
}

/// Creates and opens `dir/stem.ext`, or `dir/stem-2.ext`, ...: the first name that is free,
/// taken with `O_EXCL` so that two processes never get the same one.
pub fn create_new_file(dir: &Path, stem: &str, ext: &str) -> std::io::Result<(PathBuf, File)> {
    use std::os::unix::fs::OpenOptionsExt as _;
    for n in 1u32.. {
        let name = if n == 1 {
            format!("{stem}.{ext}")
        } else {
            format!("{stem}-{n}.{ext}")
        };
        let path = dir.join(name);
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC)
            .open(&path)
        {
            Ok(file) => return Ok((path, file)),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
    unreachable!("some name is free")
}

/// Makes `path` free for a new file: a regular file there is removed (the caller has made sure
/// that is what the user asked for); anything else there (a link, a device, a pipe, a
/// directory) is refused and left as it is.
pub fn clear_for_new_file(path: &Path) -> std::io::Result<()> {
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_file() => std::fs::remove_file(path),
        Ok(_) => Err(std::io::Error::new(
            std::io::ErrorKind::AlreadyExists,
            format!("{} is there and is not a regular file", path.display()),
        )),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(e),
    }
}

/// Writes `bytes` to a new file at `path`, after [`clear_for_new_file`]: never through a link.
pub fn replace_file(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write as _;
    use std::os::unix::fs::OpenOptionsExt as _;
    clear_for_new_file(path)?;
    let mut file = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC)
        .open(path)?;
    file.write_all(bytes)?;
    file.sync_data()
}

/// Replaces the regular file at `path` with `bytes` in one step: written beside it first and
/// renamed over it, so that an interrupted write leaves the old file whole. Anything but a
/// regular file at `path` (a link, a device) is refused and left as it is.
pub fn rewrite_in_place(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write as _;
    use std::os::unix::fs::OpenOptionsExt as _;
    let meta = std::fs::symlink_metadata(path)?;
    if !meta.file_type().is_file() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!(
                "{} is not a regular file: it is left as it is",
                path.display()
            ),
        ));
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let temp = path.with_file_name(format!(".{name}.robofish-{}.new", std::process::id()));
    let written = (|| {
        let mut file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC)
            .open(&temp)?;
        file.set_permissions(meta.permissions())?;
        file.write_all(bytes)?;
        file.sync_data()?;
        std::fs::rename(&temp, path)
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&temp);
    }
    written
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_never_reused_and_nothing_is_overwritten() {
        let dir = std::env::temp_dir().join(format!("robofish-write-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let paths: Vec<PathBuf> = (0..3)
            .map(|i| {
                write_new_file(
                    &dir,
                    "20261214-120000-session",
                    "toml",
                    format!("{i}").as_bytes(),
                )
                .unwrap()
            })
            .collect();
        let names: Vec<String> = paths
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(
            names,
            [
                "20261214-120000-session.toml",
                "20261214-120000-session-2.toml",
                "20261214-120000-session-3.toml"
            ]
        );
        for (i, p) in paths.iter().enumerate() {
            assert_eq!(std::fs::read_to_string(p).unwrap(), i.to_string());
        }
        let _ = std::fs::remove_dir_all(dir);
    }
}
