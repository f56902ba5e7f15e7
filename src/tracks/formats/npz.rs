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
        // Inflated with a bound: the array's header is read first and its declared size
        // checked, then exactly that much is read (an entry's declared size may lie, and a few
        // megabytes of deflate can inflate to gigabytes).
        let npy = read_bounded(&mut entry, bytes.len() as u64)
            .map_err(|why| TrackError::dataset(path, &name, why))?;
        let values = numbers(&npy).map_err(|why| TrackError::dataset(path, &name, why))?;
        out.insert(name, values);
    }
    Ok(out)
}

/// Where a `.npy` file's data starts: after its magic, version, header length and header.
fn data_start(head: &[u8]) -> Result<u64, String> {
    if head.len() < 10 || &head[..6] != b"\x93NUMPY" {
        return Err("not a .npy array (no \\x93NUMPY magic)".into());
    }
    match head[6] {
        1 => Ok(10 + u64::from(u16::from_le_bytes([head[8], head[9]]))),
        2 | 3 if head.len() >= 12 => {
            Ok(12 + u64::from(u32::from_le_bytes([head[8], head[9], head[10], head[11]])))
        }
        v => Err(format!(
            "a .npy array of format version {v}, which NumPy does not write"
        )),
    }
}

/// A `.npy` entry, its declared size checked against what a track's array can be and against
/// the archive's size before its data is read, and no more read than it declares.
fn read_bounded(entry: &mut impl std::io::Read, archive_bytes: u64) -> Result<Vec<u8>, String> {
    // NumPy's headers are padded to 64 bytes and at most a few hundred long; 64 KB holds any.
    let mut head = Vec::new();
    entry
        .take(64 * 1024)
        .read_to_end(&mut head)
        .map_err(|e| format!("it cannot be read: {e}"))?;
    let start = data_start(&head)?;
    let file = npyz::NpyFile::new(&head[..]).map_err(|e| format!("not a .npy array: {e}"))?;
    let values = file
        .shape()
        .iter()
        .try_fold(1u64, |n, d| n.checked_mul(*d))
        .unwrap_or(u64::MAX);
    let item = file.dtype().num_bytes().unwrap_or(1).max(1) as u64;
    crate::tracks::error::check_declared_values(values, item, archive_bytes)?;
    let total = start + values * item;
    let mut npy = Vec::with_capacity(total as usize);
    npy.extend_from_slice(&head);
    entry
        .take((total + 1).saturating_sub(head.len() as u64))
        .read_to_end(&mut npy)
        .map_err(|e| format!("it cannot be read: {e}"))?;
    if npy.len() as u64 > total {
        return Err(format!(
            "it holds more than its header declares ({values} values of {item} bytes): the \
             array is damaged, and is not read further"
        ));
    }
    Ok(npy)
}

/// A one-dimensional numeric `.npy` array as numbers.
fn numbers(npy: &[u8]) -> Result<Vec<Option<f64>>, String> {
    let file = npyz::NpyFile::new(npy).map_err(|e| format!("not a .npy array: {e}"))?;
    let shape = file.shape().to_vec();
    if shape.len() != 1 {
        let shown: Vec<String> = shape.iter().map(u64::to_string).collect();
        return Err(format!(
            "an array of shape ({}): robofish reads one value a frame (one dimension)",
            shown.join(", ")
        ));
    }
    // Believed only as far as the bytes go: the reader would reserve the declared length.
    let item_bytes = file.dtype().num_bytes().unwrap_or(1).max(1) as u64;
    if shape[0].saturating_mul(item_bytes) > npy.len() as u64 {
        return Err(format!(
            "its header declares {} values of {item_bytes} bytes, and it holds {} bytes: the \
             array is cut short or its header is damaged",
            shape[0],
            npy.len()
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
