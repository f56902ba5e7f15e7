//! The files a command reads and the files it writes, checked together before anything is
//! written: no output may be a file the command reads (its source, `--tank`, `--fish`, a
//! profile, a run), through whatever spelling, link or hard link names it; no two outputs may be
//! one file; and an output already there is replaced only with `--force`, and only if it is a
//! regular file. Compared by device and inode (what the kernel means by "the same file"), and
//! for outputs not there yet by the resolved folder and name.

use super::UsageError;
use std::os::unix::fs::MetadataExt as _;
use std::path::{Path, PathBuf};

/// A file given to the command, and the flag (or argument) it was given with.
#[derive(Clone, Debug)]
struct Named {
    flag: String,
    path: PathBuf,
}

/// The files one run of a command reads and writes.
#[derive(Clone, Debug, Default)]
pub struct FileRoles {
    reads: Vec<Named>,
    /// Folders whose files the command reads (a folder of frames).
    read_folders: Vec<Named>,
    writes: Vec<Named>,
}

/// What a path names on disk: the file's device and inode, if there is one.
fn identity(path: &Path) -> Option<(u64, u64)> {
    std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
}

/// Where a path that may not exist yet would be: its folder resolved (links, `.`, `..`), and
/// its name.
fn resolved(path: &Path) -> PathBuf {
    if let Ok(p) = std::fs::canonicalize(path) {
        return p;
    }
    let name = path.file_name().map(PathBuf::from).unwrap_or_default();
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::canonicalize(&folder)
        .unwrap_or_else(|_| std::env::current_dir().unwrap_or_default().join(folder))
        .join(name)
}

/// Whether two paths name one file: the same device and inode if both exist, else the same
/// resolved place.
pub fn same_file(a: &Path, b: &Path) -> bool {
    match (identity(a), identity(b)) {
        (Some(x), Some(y)) => x == y,
        _ => resolved(a) == resolved(b),
    }
}

impl FileRoles {
    pub fn new() -> Self {
        Self::default()
    }

    /// A file the command reads, given with `flag`.
    pub fn reads(mut self, flag: &str, path: &Path) -> Self {
        self.reads.push(Named {
            flag: flag.into(),
            path: path.to_path_buf(),
        });
        self
    }

    /// The files the command reads, each given with `flag`.
    pub fn reads_all<'p>(mut self, flag: &str, paths: impl IntoIterator<Item = &'p Path>) -> Self {
        for p in paths {
            self = self.reads(flag, p);
        }
        self
    }

    /// A file read if it is given.
    pub fn reads_if(self, flag: &str, path: Option<&Path>) -> Self {
        match path {
            Some(p) => self.reads(flag, p),
            None => self,
        }
    }

    /// A source that may be a folder of frames: then every file in it is read.
    pub fn reads_source(mut self, flag: &str, path: &Path) -> Self {
        if path.is_dir() {
            self.read_folders.push(Named {
                flag: flag.into(),
                path: path.to_path_buf(),
            });
            self
        } else {
            self.reads(flag, path)
        }
    }

    /// A file the command writes, given with `flag`.
    pub fn writes(mut self, flag: &str, path: &Path) -> Self {
        self.writes.push(Named {
            flag: flag.into(),
            path: path.to_path_buf(),
        });
        self
    }

    /// A file written if it is given.
    pub fn writes_if(self, flag: &str, path: Option<&Path>) -> Self {
        match path {
            Some(p) => self.writes(flag, p),
            None => self,
        }
    }

    /// The files `names` a command writes into the folder `dir` (given with `flag`).
    pub fn writes_in(mut self, flag: &str, dir: &Path, names: &[&str]) -> Self {
        for name in names {
            self = self.writes(&format!("{flag} ({name})"), &dir.join(name));
        }
        self
    }

    /// Whether the outputs are distinct from each other and from every input; `force` says
    /// whether an output already there may be replaced. Call before anything is written.
    pub fn check(&self, force: bool) -> Result<(), UsageError> {
        self.check_against_inputs()?;
        for w in &self.writes {
            let shown = w.path.display();
            if let Ok(m) = std::fs::symlink_metadata(&w.path) {
                if m.is_dir() {
                    return Err(UsageError(format!(
                        "{} {shown}: it is a folder; give a file to write",
                        w.flag
                    )));
                }
                if !force {
                    return Err(UsageError(format!(
                        "{} {shown}: a file is already there (--force replaces it)",
                        w.flag
                    )));
                }
                if !m.file_type().is_file() {
                    return Err(UsageError(format!(
                        "{} {shown}: it is not a regular file (a link, a pipe or a device): \
                         robofish replaces only regular files, even with --force",
                        w.flag
                    )));
                }
            }
        }
        Ok(())
    }

    /// Only that no output is an input or another output (a command with its own rules for
    /// outputs already there, such as a run's recording, checks those itself).
    pub fn check_against_inputs(&self) -> Result<(), UsageError> {
        for (i, w) in self.writes.iter().enumerate() {
            let shown = w.path.display();
            let id = identity(&w.path);
            let at = resolved(&w.path);
            for r in &self.reads {
                let same = match (id, identity(&r.path)) {
                    (Some(a), Some(b)) => a == b,
                    _ => at == resolved(&r.path),
                };
                if same {
                    return Err(UsageError(format!(
                        "{} {shown}: it is the file given as {} ({}), which this command \
                         reads; writing it would destroy it (even with --force): give \
                         another file",
                        w.flag,
                        r.flag,
                        r.path.display()
                    )));
                }
            }
            for f in &self.read_folders {
                let folder = resolved(&f.path);
                if at.parent() == Some(folder.as_path()) {
                    return Err(UsageError(format!(
                        "{} {shown}: it is in the folder of frames given as {} ({}), which \
                         this command reads: give a file elsewhere",
                        w.flag,
                        f.flag,
                        f.path.display()
                    )));
                }
            }
            for other in &self.writes[..i] {
                let same = match (id, identity(&other.path)) {
                    (Some(a), Some(b)) => a == b,
                    _ => at == resolved(&other.path),
                };
                if same {
                    return Err(UsageError(format!(
                        "{} {shown}: it is also given as {} ({}); each output needs a file \
                         of its own",
                        w.flag,
                        other.flag,
                        other.path.display()
                    )));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("robofish-roles-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn an_output_that_is_an_input_by_any_name_is_refused_even_with_force() {
        let dir = temp_dir("alias");
        let input = dir.join("v.mp4");
        std::fs::write(&input, b"video").unwrap();
        std::fs::hard_link(&input, dir.join("hard.mp4")).unwrap();
        std::os::unix::fs::symlink(&input, dir.join("soft.mp4")).unwrap();
        let spellings = [
            dir.join("v.mp4"),
            dir.join(".").join("v.mp4"),
            dir.join("hard.mp4"),
            dir.join("soft.mp4"),
            dir.join("sub/../v.mp4"),
        ];
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        for out in &spellings {
            let roles = FileRoles::new()
                .reads("SOURCE", &input)
                .writes("--out", out);
            let e = roles.check(true).unwrap_err().0;
            assert!(e.contains("SOURCE") && e.contains("destroy"), "{e}");
        }
        assert_eq!(std::fs::read(&input).unwrap(), b"video");
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn two_outputs_on_one_file_are_refused_before_either_exists() {
        let dir = temp_dir("twice");
        let a = dir.join("x");
        let roles = FileRoles::new()
            .writes("--out", &a)
            .writes("--svg", &dir.join("./x"));
        let e = roles.check(false).unwrap_err().0;
        assert!(e.contains("--svg") && e.contains("--out"), "{e}");
        assert!(!a.exists());
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn an_output_already_there_needs_force_and_must_be_a_regular_file() {
        let dir = temp_dir("there");
        let out = dir.join("out.csv");
        std::fs::write(&out, b"old").unwrap();
        let roles = FileRoles::new().writes("--out", &out);
        assert!(roles.check(false).unwrap_err().0.contains("--force"));
        assert!(roles.check(true).is_ok());
        let link = dir.join("link.csv");
        std::os::unix::fs::symlink("/dev/null", &link).unwrap();
        let e = FileRoles::new()
            .writes("--out", &link)
            .check(true)
            .unwrap_err()
            .0;
        assert!(e.contains("not a regular file"), "{e}");
        let _ = std::fs::remove_dir_all(dir);
    }
}
