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
}

/// A dataset's values as numbers, and its shape as stored (row-major, as h5py shows it).
pub struct Array {
    pub shape: Vec<usize>,
    pub values: Vec<f64>,
}

impl<'a> H5<'a> {
    pub fn open(path: &'a Path, bytes: &[u8]) -> Result<Self, TrackError> {
        let file = hdf5_pure::File::from_bytes(bytes.to_vec()).map_err(|e| {
            TrackError::file(path, format!("not an HDF5 file that can be read: {e}"))
        })?;
        Ok(Self { path, file })
    }

    /// The datasets at the file's root.
    pub fn datasets(&self) -> Result<Vec<String>, TrackError> {
        self.file
            .root()
            .datasets()
            .map_err(|e| TrackError::file(self.path, format!("its datasets cannot be listed: {e}")))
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
        let values = ds.read_f64().map_err(broken)?;
        if values.len() != shape.iter().product::<usize>() {
            return Err(TrackError::dataset(
                self.path,
                name,
                format!(
                    "{} values for a shape of {shape:?}: the dataset is cut short",
                    values.len()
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
        if ds.shape().map_err(broken)?.iter().product::<u64>() == 0 {
            return Ok(Vec::new());
        }
        ds.read_string().map_err(broken)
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
        let x = match v {
            AttrValue::F64(x) => *x,
            AttrValue::F32(x) => f64::from(*x),
            AttrValue::I64(x) => *x as f64,
            AttrValue::I32(x) => f64::from(*x),
            AttrValue::U64(x) => *x as f64,
            AttrValue::U32(x) => f64::from(*x),
            AttrValue::I16(x) => f64::from(*x),
            AttrValue::U16(x) => f64::from(*x),
            AttrValue::I8(x) => f64::from(*x),
            AttrValue::U8(x) => f64::from(*x),
            other => {
                return Err(TrackError {
                    path: self.path.to_path_buf(),
                    place: crate::tracks::error::Place::File,
                    field: Some(name.to_string()),
                    why: format!("{other:?} is not a number"),
                });
            }
        };
        Ok(Some(x))
    }
}
