//! An HDF5 file, read with the pure-Rust `hdf5-pure` (no libhdf5 to build or install): the
//! datasets and attributes the trackers' exports hold (gzip-compressed chunks included, as
//! h5py writes them).

use crate::tracks::error::TrackError;
use hdf5_pure::AttrValue;
use std::path::Path;

/// An open HDF5 file and where it came from, for messages.
pub struct H5<'a> {
    path: &'a Path,
    file: hdf5_pure::File,
    /// The file's size, against which a dataset's declared size is believed or not.
    file_bytes: u64,
}

/// A dataset's values as numbers, and its shape as stored (row-major, as h5py shows it).
pub struct Array {
    pub shape: Vec<usize>,
    pub values: Vec<f64>,
}

/// A dataset's shape as h5py shows it: `3, 2, 100`.
pub fn shape_text(shape: &[usize]) -> String {
    shape
        .iter()
        .map(usize::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}

/// An attribute's numbers (one for a scalar), or what it is instead, in a user's words.
fn attribute_numbers(v: &AttrValue) -> Result<Vec<f64>, String> {
    fn all<T: Copy + Into<f64>>(v: &[T]) -> Vec<f64> {
        v.iter().map(|x| (*x).into()).collect()
    }
    Ok(match v {
        AttrValue::F64(x) => vec![*x],
        AttrValue::F32(x) => vec![f64::from(*x)],
        AttrValue::I64(x) => vec![*x as f64],
        AttrValue::U64(x) => vec![*x as f64],
        AttrValue::I32(x) => vec![f64::from(*x)],
        AttrValue::U32(x) => vec![f64::from(*x)],
        AttrValue::I16(x) => vec![f64::from(*x)],
        AttrValue::U16(x) => vec![f64::from(*x)],
        AttrValue::I8(x) => vec![f64::from(*x)],
        AttrValue::U8(x) => vec![f64::from(*x)],
        AttrValue::F64Array(v) => v.clone(),
        AttrValue::F32Array(v) => all(v),
        AttrValue::I64Array(v) => v.iter().map(|x| *x as f64).collect(),
        AttrValue::U64Array(v) => v.iter().map(|x| *x as f64).collect(),
        AttrValue::I32Array(v) => all(v),
        AttrValue::U32Array(v) => all(v),
        AttrValue::I16Array(v) => all(v),
        AttrValue::U16Array(v) => all(v),
        AttrValue::I8Array(v) => all(v),
        AttrValue::U8Array(v) => all(v),
        AttrValue::String(s)
        | AttrValue::AsciiString(s)
        | AttrValue::VarLenString(s)
        | AttrValue::StringSized { value: s, .. }
        | AttrValue::AsciiStringSized { value: s, .. } => {
            return Err(format!("the text `{s}`"));
        }
        AttrValue::StringArray(v)
        | AttrValue::AsciiStringArray(v)
        | AttrValue::VarLenStringArray(v)
        | AttrValue::VarLenAsciiCharArray(v)
        | AttrValue::StringArraySized { values: v, .. }
        | AttrValue::AsciiStringArraySized { values: v, .. } => {
            return Err(format!("the texts `{}`", v.join("`, `")));
        }
        _ => return Err("a value of a type robofish does not read".into()),
    })
}

impl<'a> H5<'a> {
    pub fn open(path: &'a Path, bytes: &[u8]) -> Result<Self, TrackError> {
        let file = hdf5_pure::File::from_bytes(bytes.to_vec()).map_err(|e| {
            TrackError::file(path, format!("not an HDF5 file that can be read: {e}"))
        })?;
        Ok(Self {
            path,
            file,
            file_bytes: bytes.len() as u64,
        })
    }

    /// The datasets at the file's root.
    pub fn datasets(&self) -> Result<Vec<String>, TrackError> {
        self.file
            .root()
            .datasets()
            .map_err(|e| TrackError::file(self.path, format!("its datasets cannot be listed: {e}")))
    }

    /// What the file holds, its groups walked: `df_with_missing/table, ...`, at most `limit`
    /// names (a file of thousands of datasets is summarised, not listed).
    pub fn contents(&self, limit: usize) -> Vec<String> {
        fn walk(group: &hdf5_pure::Group, prefix: &str, out: &mut Vec<String>, limit: usize) {
            for name in group.datasets().unwrap_or_default() {
                if out.len() >= limit {
                    return;
                }
                out.push(format!("{prefix}{name}"));
            }
            for name in group.groups().unwrap_or_default() {
                if out.len() >= limit || prefix.matches('/').count() >= 4 {
                    return;
                }
                if let Ok(inner) = group.group(&name) {
                    walk(&inner, &format!("{prefix}{name}/"), out, limit);
                }
            }
        }
        let mut out = vec![];
        walk(&self.file.root(), "", &mut out, limit);
        out
    }

    /// Whether the file is a pandas table (`DataFrame.to_hdf`, through PyTables): a group
    /// holding a `table` dataset, as DeepLabCut's `.h5` output is (`df_with_missing/table`).
    pub fn pandas_table(&self) -> Option<String> {
        let root = self.file.root();
        root.groups().unwrap_or_default().into_iter().find(|g| {
            root.group(g)
                .and_then(|inner| inner.datasets())
                .is_ok_and(|d| d.iter().any(|n| n == "table"))
        })
    }

    pub fn has(&self, name: &str) -> bool {
        self.datasets().is_ok_and(|d| d.iter().any(|n| n == name))
    }

    fn missing(&self, name: &str, what: &str) -> TrackError {
        let held = self.datasets().map(|d| d.join(", ")).unwrap_or_default();
        TrackError::dataset(
            self.path,
            name,
            format!("not in the file ({what}); the file holds: {held}"),
        )
    }

    /// How many values dataset `name` declares, checked before a byte is allocated for them:
    /// a small file can declare 10^9 values (sparse or chunked) that the reader would reserve
    /// at once.
    fn believe_declared(&self, ds: &hdf5_pure::Dataset, name: &str) -> Result<u64, TrackError> {
        let shape = ds
            .shape()
            .map_err(|e| TrackError::dataset(self.path, name, e.to_string()))?;
        let declared = shape
            .iter()
            .try_fold(1u64, |n, d| n.checked_mul(*d))
            .unwrap_or(u64::MAX);
        let item = ds.element_size().unwrap_or(8);
        crate::tracks::error::check_declared_values(declared, item, self.file_bytes)
            .map_err(|why| TrackError::dataset(self.path, name, why))?;
        Ok(declared)
    }

    /// A numeric dataset.
    pub fn numbers(&self, name: &str, what: &str) -> Result<Array, TrackError> {
        if !self.has(name) {
            return Err(self.missing(name, what));
        }
        let broken = |e: hdf5_pure::Error| TrackError::dataset(self.path, name, e.to_string());
        let ds = self.file.dataset(name).map_err(broken)?;
        let shape: Vec<usize> = ds
            .shape()
            .map_err(broken)?
            .into_iter()
            .map(|d| d as usize)
            .collect();
        self.believe_declared(&ds, name)?;
        let values = ds.read_f64().map_err(broken)?;
        if values.len() != shape.iter().product::<usize>() {
            return Err(TrackError::dataset(
                self.path,
                name,
                format!(
                    "{} values for a shape of ({}): the dataset is cut short",
                    values.len(),
                    shape_text(&shape)
                ),
            ));
        }
        Ok(Array { shape, values })
    }

    /// A dataset of strings (h5py's fixed-length bytes or variable-length strings).
    pub fn strings(&self, name: &str, what: &str) -> Result<Vec<String>, TrackError> {
        if !self.has(name) {
            return Err(self.missing(name, what));
        }
        let broken = |e: hdf5_pure::Error| TrackError::dataset(self.path, name, e.to_string());
        let ds = self.file.dataset(name).map_err(broken)?;
        if self.believe_declared(&ds, name)? == 0 {
            return Ok(Vec::new());
        }
        ds.read_string().map_err(broken)
    }

    /// A text attribute of the root or of a dataset, if there (sleap-io's `dims`, a JSON list
    /// naming the axes); a non-text value is an error naming the attribute.
    pub fn text_attribute(
        &self,
        dataset: Option<&str>,
        name: &str,
    ) -> Result<Option<String>, TrackError> {
        let attrs = match dataset {
            None => self.file.root().attrs(),
            Some(d) => self.file.dataset(d).and_then(|ds| ds.attrs()),
        }
        .map_err(|e| TrackError::file(self.path, format!("its attributes cannot be read: {e}")))?;
        match attrs.get(name) {
            None => Ok(None),
            Some(
                AttrValue::String(s)
                | AttrValue::AsciiString(s)
                | AttrValue::VarLenString(s)
                | AttrValue::StringSized { value: s, .. }
                | AttrValue::AsciiStringSized { value: s, .. },
            ) => Ok(Some(s.clone())),
            Some(_) => Err(TrackError {
                path: self.path.to_path_buf(),
                place: match dataset {
                    Some(d) => crate::tracks::error::Place::Dataset(d.to_string()),
                    None => crate::tracks::error::Place::File,
                },
                field: Some(name.to_string()),
                why: "not a text".into(),
            }),
        }
    }

    /// A number attribute of the root or of a dataset, if there.
    pub fn number_attribute(
        &self,
        dataset: Option<&str>,
        name: &str,
    ) -> Result<Option<f64>, TrackError> {
        let attrs = match dataset {
            None => self.file.root().attrs(),
            Some(d) => self.file.dataset(d).and_then(|ds| ds.attrs()),
        }
        .map_err(|e| TrackError::file(self.path, format!("its attributes cannot be read: {e}")))?;
        let Some(v) = attrs.get(name) else {
            return Ok(None);
        };
        let blame = |why: String| TrackError {
            path: self.path.to_path_buf(),
            place: crate::tracks::error::Place::File,
            field: Some(name.to_string()),
            why,
        };
        let x = match attribute_numbers(v) {
            Ok(numbers) if numbers.len() == 1 => numbers[0],
            Ok(numbers) => {
                let shown: Vec<String> = numbers
                    .iter()
                    .take(4)
                    .map(|x| crate::config::error::number(*x))
                    .collect();
                return Err(blame(format!(
                    "{} values ({}{}) where one number is expected",
                    numbers.len(),
                    shown.join(", "),
                    if numbers.len() > 4 { ", ..." } else { "" }
                )));
            }
            Err(what) => return Err(blame(format!("{what} is not a number"))),
        };
        Ok(Some(x))
    }
}
