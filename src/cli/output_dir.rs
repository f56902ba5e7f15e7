//! The folder a batch command (`study`, `optimize`) writes into, checked before the work starts:
//! a usage error (exit 2) then costs nothing, where after a search of minutes it would cost the
//! search. An earlier run's files there are never replaced without `--force`.

use super::UsageError;
use super::file_roles::FileRoles;
use std::path::{Path, PathBuf};

/// `--out` as given, or `logs/KIND-YYYYmmdd-HHMMSS` (UTC) when it is not.
pub fn given_or_dated(out: Option<&Path>, kind: &str) -> PathBuf {
    out.map(Path::to_path_buf).unwrap_or_else(|| {
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs() as i64);
        PathBuf::from("logs").join(format!(
            "{kind}-{}",
            crate::recording::writer::utc_stamp(now)
        ))
    })
}

/// [`prepare`], after checking that none of the results would land on a file the command
/// reads (`reads`: its fish file, its runs).
pub fn prepare_reading(
    flag: &str,
    dir: &Path,
    names: &[&str],
    force: bool,
    reads: FileRoles,
) -> Result<(), UsageError> {
    reads.writes_in(flag, dir, names).check_against_inputs()?;
    prepare(flag, dir, names, force)
}

/// Makes `dir` (given with `flag`) ready for files named `names`: it is, or can be made, a
/// directory robofish can write in, and none of those files is there, unless `force`; even
/// with `force`, only regular files are ever replaced.
pub fn prepare(flag: &str, dir: &Path, names: &[&str], force: bool) -> Result<(), UsageError> {
    let shown = dir.display();
    if std::fs::symlink_metadata(dir).is_ok() && !std::fs::metadata(dir).is_ok_and(|t| t.is_dir()) {
        return Err(UsageError(format!(
            "{flag} {shown}: it is not a directory; give a folder for the results"
        )));
    }
    std::fs::create_dir_all(dir)
        .map_err(|e| UsageError(format!("{flag} {shown}: cannot create it: {e}")))?;
    // Writable: a file is made and removed (never one of the results' names).
    let probe = crate::config::write::create_new_file(dir, ".robofish-probe", "tmp")
        .map_err(|e| UsageError(format!("{flag} {shown}: cannot write in it: {e}")))?;
    let _ = std::fs::remove_file(&probe.0);
    let mut earlier = vec![];
    for name in names {
        let path = dir.join(name);
        match std::fs::symlink_metadata(&path) {
            Ok(m) if !m.file_type().is_file() => {
                return Err(UsageError(format!(
                    "{flag} {shown}: {name} there is not a regular file; robofish replaces only \
                     its own results"
                )));
            }
            Ok(_) => earlier.push(*name),
            Err(_) => {}
        }
    }
    if !earlier.is_empty() && !force {
        return Err(UsageError(format!(
            "{flag} {shown}: it holds an earlier run's {}; give another folder, or add --force \
             to overwrite them",
            earlier.join(", ")
        )));
    }
    Ok(())
}
