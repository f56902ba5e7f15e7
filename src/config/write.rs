//! Writing an operator's file without ever replacing one: a session's recorded profile gets a
//! name of its own even when two are saved within the same second.

use std::path::{Path, PathBuf};

/// Creates `dir/stem.ext`, or `dir/stem-2.ext`, ... whichever does not exist yet (never
/// overwriting a file), and writes `bytes` to it.
pub fn write_new_file(dir: &Path, stem: &str, ext: &str, bytes: &[u8]) -> std::io::Result<PathBuf> {
    use std::io::Write as _;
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
            .open(&path)
        {
            Ok(mut file) => {
                file.write_all(bytes)?;
                return Ok(path);
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
    unreachable!("some name is free")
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
