//! Reading recordings back through Rerun's own decoder and store (`ChunkStore`), so a file is
//! read the way the viewer reads it, whoever wrote it.

use rerun::{ChunkStore, ChunkStoreConfig, ComponentIdentifier, StoreKind, TimelineName};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    #[error("{}: cannot open the recording: {source}", path.display())]
    Open {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: not a readable Rerun recording: {message}", path.display())]
    Decode { path: PathBuf, message: String },
    #[error("{}: the file holds no recording", path.display())]
    Empty { path: PathBuf },
}

/// One recording's data.
pub struct RecordingData {
    store: ChunkStore,
}

fn component(name: &'static str) -> ComponentIdentifier {
    ComponentIdentifier::from_static_str(name)
}

impl RecordingData {
    pub fn read(path: &Path) -> Result<Self, ReadError> {
        let mut file = std::fs::File::open(path).map_err(|source| ReadError::Open {
            path: path.to_path_buf(),
            source,
        })?;
        let stores = ChunkStore::from_rrd_reader(&ChunkStoreConfig::ALL_DISABLED, &mut file)
            .map_err(|e| ReadError::Decode {
                path: path.to_path_buf(),
                message: format!("{e:#}"),
            })?;
        let store = stores
            .into_iter()
            .find(|(id, _)| id.kind() == StoreKind::Recording)
            .map(|(_, s)| s)
            .ok_or_else(|| ReadError::Empty {
                path: path.to_path_buf(),
            })?;
        Ok(Self { store })
    }

    pub fn entities(&self) -> BTreeSet<String> {
        self.store
            .all_entities()
            .into_iter()
            .map(|e| e.to_string())
            .collect()
    }

    pub fn timelines(&self) -> BTreeSet<String> {
        self.store
            .iter_physical_chunks()
            .flat_map(|c| {
                c.timelines()
                    .keys()
                    .map(|t| t.to_string())
                    .collect::<Vec<_>>()
            })
            .collect()
    }

    /// `(time on timeline, value)` of a `Scalars` entity, in time order. Duration timelines
    /// are in nanoseconds.
    pub fn scalars(&self, entity: &str, timeline: &'static str) -> Vec<(i64, f64)> {
        let c = component("Scalars:scalars");
        let timeline = TimelineName::from_static_str(timeline);
        let mut out: Vec<(i64, f64)> = vec![];
        for chunk in self.store.iter_physical_chunks() {
            if chunk.entity_path().to_string() != entity {
                continue;
            }
            let times = chunk.iter_component_indices(timeline, c);
            let values = chunk.iter_slices::<f64>(c);
            for ((t, _), v) in times.zip(values) {
                if let Some(x) = v.first() {
                    out.push((t.as_i64(), *x));
                }
            }
        }
        out.sort_by_key(|(t, _)| *t);
        out
    }

    /// `(time, text)` of a `TextLog` entity, in time order.
    pub fn text_log(&self, entity: &str, timeline: &'static str) -> Vec<(i64, String)> {
        let c = component("TextLog:text");
        let timeline = TimelineName::from_static_str(timeline);
        let mut out = vec![];
        for chunk in self.store.iter_physical_chunks() {
            if chunk.entity_path().to_string() != entity {
                continue;
            }
            let times = chunk.iter_component_indices(timeline, c);
            let values = chunk.iter_slices::<String>(c);
            for ((t, _), v) in times.zip(values) {
                if let Some(s) = v.first() {
                    out.push((t.as_i64(), s.to_string()));
                }
            }
        }
        out.sort_by_key(|(t, _)| *t);
        out
    }
}
