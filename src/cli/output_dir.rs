//! The folder a batch command (`study`, `optimize`) writes into, checked before the work starts:
//! a usage error (exit 2) then costs nothing, where after a search of minutes it would cost the
//! search. An earlier run's files there are never replaced without `--force`.

use super::UsageError;
use std::path::Path;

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
