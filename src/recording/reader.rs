//! Reading recordings back through Rerun's own decoder and store (`ChunkStore`), so a file is
//! read the way the viewer reads it, whoever wrote it.

use super::framing::{self, Damage, NotARecording};
use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};
use rerun::{ChunkStore, ChunkStoreConfig, ComponentIdentifier, StoreKind, TimelineName};
use std::collections::{BTreeMap, BTreeSet};
use std::io::{Read as _, Seek as _};
use std::path::{Path, PathBuf};
use std::sync::Arc;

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

/// One view of the recording's blueprint, as the viewer will read it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BlueprintView {
    pub name: String,
    /// `2D`, `TimeSeries`, `TextLog`, `TextDocument`.
    pub class: String,
    pub origin: String,
    /// Its entity queries, `$origin` already replaced.
    pub queries: Vec<String>,
}

/// One recording's data.
pub struct RecordingData {
    store: ChunkStore,
    /// The layout it opens on, if it has one.
    blueprint: Option<ChunkStore>,
    /// What is wrong with the file, if anything: a file cut short (a crash, `kill -9`, a full
    /// disk) or corrupted is read up to its last whole message, and this says which and where.
    pub damage: Option<Damage>,
    /// The bytes of whole messages from the file's start (all of it, unless it is damaged).
    pub whole_bytes: u64,
}

/// An entity path as Rerun stores it, with its leading `/`.
fn stored(entity: &str) -> String {
    if entity.starts_with('/') {
        entity.to_string()
    } else {
        format!("/{entity}")
    }
}

fn component(name: &'static str) -> ComponentIdentifier {
    ComponentIdentifier::from_static_str(name)
}

impl RecordingData {
    /// Reads a recording with Rerun's decoder into Rerun's store. The framing is scanned first
    /// (see [`super::framing`]), so the decoder sees only whole messages and never allocates
    /// what a damaged header announces; messages are inserted one by one, so a damaged file
    /// keeps everything before the damage.
    pub fn read(path: &Path) -> Result<Self, ReadError> {
        let open_error = |source| ReadError::Open {
            path: path.to_path_buf(),
            source,
        };
        let decode_error = |message: String| ReadError::Decode {
            path: path.to_path_buf(),
            message,
        };
        let meta = std::fs::metadata(path).map_err(open_error)?;
        if !meta.is_file() {
            return Err(decode_error(
                "it is not a regular file (a directory, a pipe or a device)".into(),
            ));
        }
        let mut file = std::fs::File::open(path).map_err(open_error)?;
        let scan = match framing::scan(&mut file, meta.len()).map_err(open_error)? {
            Ok(scan) => scan,
            Err(NotARecording::Empty) => {
                return Err(ReadError::Empty {
                    path: path.to_path_buf(),
                });
            }
            Err(NotARecording::WrongMagic(magic)) => {
                return Err(decode_error(format!(
                    "it does not start with a Rerun stream header (RRF2) but with {magic:02x?}"
                )));
            }
        };
        let offsets = framing::message_offsets(&mut file, scan.whole_bytes).map_err(open_error)?;
        file.seek(std::io::SeekFrom::Start(0)).map_err(open_error)?;
        let whole = std::io::BufReader::new(file).take(scan.whole_bytes);
        let mut decoder =
            DecoderApp::decode_eager(whole).map_err(|e| decode_error(e.to_string()))?;
        let mut stores: BTreeMap<_, ChunkStore> = BTreeMap::new();
        let mut damage = scan.damage.clone();
        // What is read whole: up to the first message that does not decode, if one does not.
        let mut readable_bytes = scan.whole_bytes;
        let mut corrupt = |n: usize, e: String| {
            let offset = offsets.get(n).copied().unwrap_or(scan.whole_bytes);
            readable_bytes = offset;
            Damage::Corrupt {
                offset,
                detail: format!("message {n} is framed but does not decode: {e}"),
            }
        };
        // Rerun's and Arrow's decoders may panic on bad bytes inside a well-framed message (an
        // offset past a buffer's end): each message is decoded and stored contained, and one
        // that panics is damage at its byte like one that fails.
        for n in 0.. {
            let next = crate::platform::contained::contain(|| decoder.next());
            let message = match next {
                Ok(None) => break,
                Ok(Some(Ok(m))) => m,
                Ok(Some(Err(e))) => {
                    damage = Some(corrupt(n, e.to_string()));
                    break;
                }
                Err(panic) => {
                    damage = Some(corrupt(n, format!("the decoder failed on it: {panic}")));
                    break;
                }
            };
            match message {
                LogMsg::SetStoreInfo(info) => {
                    let id = info.info.store_id.clone();
                    stores
                        .entry(id.clone())
                        .or_insert_with(|| ChunkStore::new(id, ChunkStoreConfig::ALL_DISABLED));
                }
                LogMsg::ArrowMsg(id, arrow) => {
                    let Some(store) = stores.get_mut(&id) else {
                        continue;
                    };
                    let inserted = crate::platform::contained::contain(|| {
                        Chunk::from_arrow_msg(&arrow)
                            .map_err(|e| e.to_string())
                            .and_then(|chunk| {
                                store
                                    .insert_chunk(&Arc::new(chunk))
                                    .map_err(|e| e.to_string())
                            })
                    })
                    .unwrap_or_else(|panic| Err(format!("the decoder failed on it: {panic}")));
                    if let Err(e) = inserted {
                        damage = Some(corrupt(n, e));
                        break;
                    }
                }
                LogMsg::BlueprintActivationCommand(_) => {}
            }
        }
        let blueprint = stores
            .iter()
            .find(|(id, _)| id.kind() == StoreKind::Blueprint)
            .map(|(id, _)| id.clone())
            .and_then(|id| stores.remove(&id));
        let store = stores
            .into_iter()
            .find(|(id, _)| id.kind() == StoreKind::Recording)
            .map(|(_, s)| s)
            .ok_or_else(|| match &damage {
                Some(d) => decode_error(format!("no recording could be read from it: {d}")),
                None => ReadError::Empty {
                    path: path.to_path_buf(),
                },
            })?;
        Ok(Self {
            store,
            blueprint,
            damage,
            whole_bytes: readable_bytes,
        })
    }

    /// The recording's store: its application and recording ids.
    pub fn store_id(&self) -> rerun::external::re_log_types::StoreId {
        self.store.id()
    }

    /// The views of the recording's blueprint: name, class, origin and queries.
    pub fn blueprint_views(&self) -> Vec<BlueprintView> {
        let Some(bp) = &self.blueprint else {
            return vec![];
        };
        let strings = |entity: &str, name: &'static str| -> Vec<String> {
            bp.iter_physical_chunks()
                .filter(|c| c.entity_path().to_string() == entity)
                .flat_map(|c| c.iter_slices::<String>(component(name)).collect::<Vec<_>>())
                .flat_map(|v| v.iter().map(|s| s.to_string()).collect::<Vec<_>>())
                .collect()
        };
        let mut views: Vec<String> = bp
            .all_entities()
            .into_iter()
            .map(|e| e.to_string())
            .filter(|e| e.starts_with("/view/") && e.matches('/').count() == 2)
            .collect();
        views.sort();
        views
            .into_iter()
            .map(|path| {
                let origin = strings(&path, "ViewBlueprint:space_origin")
                    .pop()
                    .unwrap_or_else(|| "/".into());
                BlueprintView {
                    name: strings(&path, "ViewBlueprint:display_name")
                        .pop()
                        .unwrap_or_default(),
                    class: strings(&path, "ViewBlueprint:class_identifier")
                        .pop()
                        .unwrap_or_default(),
                    queries: strings(&format!("{path}/ViewContents"), "ViewContents:query")
                        .into_iter()
                        .map(|q| q.replace("$origin", &origin))
                        .collect(),
                    origin,
                }
            })
            .collect()
    }

    /// Entities with data on a timeline (not only static styling or documents).
    pub fn entities_over_time(&self) -> BTreeSet<String> {
        self.store
            .iter_physical_chunks()
            .filter(|c| !c.is_static())
            .map(|c| c.entity_path().to_string())
            .collect()
    }

    /// The text of a static `TextDocument` entity.
    pub fn text_document(&self, entity: &str) -> Option<String> {
        let entity = stored(entity);
        let c = component("TextDocument:text");
        self.store
            .iter_physical_chunks()
            .filter(|chunk| chunk.entity_path().to_string() == entity)
            .flat_map(|chunk| chunk.iter_slices::<String>(c).collect::<Vec<_>>())
            .find_map(|v| v.first().map(|s| s.to_string()))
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
    /// are in nanoseconds. An entity of several series gives its first.
    pub fn scalars(&self, entity: &str, timeline: &'static str) -> Vec<(i64, f64)> {
        self.scalars_at(entity, 0, timeline)
    }

    /// Series `instance` of a `Scalars` entity that holds several (joint 1 and joint 2...).
    pub fn scalars_at(
        &self,
        entity: &str,
        instance: usize,
        timeline: &'static str,
    ) -> Vec<(i64, f64)> {
        let entity = stored(entity);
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
                if let Some(x) = v.get(instance) {
                    out.push((t.as_i64(), *x));
                }
            }
        }
        out.sort_by_key(|(t, _)| *t);
        out
    }

    /// `(time, text)` of a `TextLog` entity, in time order.
    pub fn text_log(&self, entity: &str, timeline: &'static str) -> Vec<(i64, String)> {
        self.texts_over_time(entity, "TextLog:text", timeline)
    }

    /// `(time, text)` of a `TextDocument` entity logged over time (the closing report), in time
    /// order.
    pub fn text_documents(&self, entity: &str, timeline: &'static str) -> Vec<(i64, String)> {
        self.texts_over_time(entity, "TextDocument:text", timeline)
    }

    fn texts_over_time(
        &self,
        entity: &str,
        component_name: &'static str,
        timeline: &'static str,
    ) -> Vec<(i64, String)> {
        let entity = stored(entity);
        let c = component(component_name);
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
