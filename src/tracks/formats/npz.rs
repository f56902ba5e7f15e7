//! NumPy's NPZ archive (`np.savez`, `np.savez_compressed`): a ZIP of `.npy` files, one an
//! array. Only one-dimensional numeric arrays are read, as numbers, with NaN and inf as gaps.

use crate::tracks::error::TrackError;
use std::collections::HashMap;
use std::io::{Cursor, Read as _};
use std::path::Path;

/// The arrays' names in an NPZ.
pub fn names(path: &Path, bytes: &[u8]) -> Result<Vec<String>, TrackError> {
    let archive = open(path, bytes)?;
    archive
        .file_names()
        .map(|n| {
            n.map(|n| n.strip_suffix(".npy").unwrap_or(&n).to_string())
                .map_err(|e| TrackError::file(path, format!("an entry's name cannot be read: {e}")))
        })
        .collect()
}

fn open<'b>(path: &Path, bytes: &'b [u8]) -> Result<zip::ZipArchive<Cursor<&'b [u8]>>, TrackError> {
    zip::ZipArchive::new(Cursor::new(bytes)).map_err(|e| {
        TrackError::file(
            path,
            format!("not an NPZ archive NumPy reads (a ZIP of .npy arrays): {e}"),
        )
    })
}

/// The arrays whose names `wanted` accepts, as numbers (a value that is NaN or infinite is a
/// gap).
pub fn read(
    path: &Path,
    bytes: &[u8],
    wanted: impl Fn(&str) -> bool,
) -> Result<HashMap<String, Vec<Option<f64>>>, TrackError> {
    let mut archive = open(path, bytes)?;
    let mut out = HashMap::new();
    for i in 0..archive.len() {
        let mut entry = archive
            .by_index(i)
            .map_err(|e| TrackError::file(path, format!("entry {i} cannot be read: {e}")))?;
        let entry_name = entry
            .name()
            .map_err(|e| TrackError::file(path, format!("entry {i}'s name cannot be read: {e}")))?
            .to_string();
        let name = entry_name
            .strip_suffix(".npy")
            .unwrap_or(&entry_name)
            .to_string();
        if !wanted(&name) {
            continue;
        }
        let mut npy = Vec::with_capacity(entry.size().min(1 << 30) as usize);
        entry
            .read_to_end(&mut npy)
            .map_err(|e| TrackError::dataset(path, &name, format!("it cannot be read: {e}")))?;
        let values = numbers(&npy).map_err(|why| TrackError::dataset(path, &name, why))?;
        out.insert(name, values);
    }
    Ok(out)
}

/// A one-dimensional numeric `.npy` array as numbers.
fn numbers(npy: &[u8]) -> Result<Vec<Option<f64>>, String> {
    let file = npyz::NpyFile::new(npy).map_err(|e| format!("not a .npy array: {e}"))?;
    let shape = file.shape().to_vec();
    if shape.len() != 1 {
        return Err(format!(
            "an array of shape {shape:?}: robofish reads one value a frame (one dimension)"
        ));
    }
    let descr = file.dtype().descr();
    let gap = |v: f64| v.is_finite().then_some(v);
    let kind = descr
        .trim_matches('\'')
        .trim_start_matches(['<', '>', '|', '=']);
    let values: Vec<Option<f64>> = match kind {
        "f8" => file
            .into_vec::<f64>()
            .map(|v| v.into_iter().map(gap).collect()),
        "f4" => file
            .into_vec::<f32>()
            .map(|v| v.into_iter().map(|x| gap(f64::from(x))).collect()),
        "i8" => file
            .into_vec::<i64>()
            .map(|v| v.into_iter().map(|x| Some(x as f64)).collect()),
        "i4" => file
            .into_vec::<i32>()
            .map(|v| v.into_iter().map(|x| Some(f64::from(x))).collect()),
        "u8" => file
            .into_vec::<u64>()
            .map(|v| v.into_iter().map(|x| Some(x as f64)).collect()),
        "u4" => file
            .into_vec::<u32>()
            .map(|v| v.into_iter().map(|x| Some(f64::from(x))).collect()),
        "u1" => file
            .into_vec::<u8>()
            .map(|v| v.into_iter().map(|x| Some(f64::from(x))).collect()),
        "b1" => file.into_vec::<bool>().map(|v| {
            v.into_iter()
                .map(|x| Some(f64::from(u8::from(x))))
                .collect()
        }),
        other => {
            return Err(format!(
                "an array of `{other}`: robofish reads float and integer arrays"
            ));
        }
    }
    .map_err(|e| format!("its values cannot be read: {e}"))?;
    if values.len() as u64 != shape[0] {
        return Err(format!(
            "{} values where its header says {}: the array is cut short",
            values.len(),
            shape[0]
        ));
    }
    Ok(values)
}
