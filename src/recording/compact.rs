//! Compacting a finished recording: its many small chunks merged into few large ones.
//!
//! While a session runs, the writer flushes to disk every [`super::writer::FLUSH_INTERVAL`], so a
//! crash or a `kill -9` loses less than a second. But every flush writes one chunk per entity,
//! and every chunk carries its own Arrow schema (about 1.4 kB): at 50 Hz that overhead, not the
//! data, is most of the file. When the session ends cleanly the file is read back through
//! Rerun's decoder, each entity's consecutive chunks are concatenated (Rerun's own
//! `Chunk::concat_and_sort`) up to the viewer's thresholds (4096 rows or 384 kB a chunk, Rerun's
//! `ChunkStoreConfig::DEFAULT`), written with Rerun's encoder to a temporary file beside it as
//! they fill, and the temporary file is renamed over the recording.
//!
//! **Memory is bounded whatever the session's length**: one chunk under construction per entity
//! (a few tens of entities at most 384 kB each) and the encoder's index of the chunks written
//! (a few dozen bytes each), never the whole file. A 10 h session (about 280 MB compacted, a
//! little over a gigabyte as written) compacts in the same few tens of megabytes as a 10 min one.
//!
//! Only the file this run created is ever replaced (see [`super::output_file`]); a file cut short
//! is never compacted (nothing ends it cleanly), and stays readable.

use super::output_file::{OwnedFile, create_temp};
use rerun::external::re_log_encoding::{DecoderApp, Encoder};
use rerun::external::re_log_types::{LogMsg, StoreId};
use rerun::log::Chunk;
use rerun::{ChunkStoreConfig, SizeBytes as _};
use std::collections::{BTreeMap, BTreeSet};
use std::io::Write as _;

/// Sizes before and after, in bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Compacted {
    pub before_bytes: u64,
    pub after_bytes: u64,
}

/// What a chunk may be merged with: the same store, entity and timelines.
type GroupKey = (StoreId, String, BTreeSet<String>);

/// Writes messages to the temporary file, merging each group's chunks as they come.
struct Merger<W: std::io::Write> {
    encoder: Encoder<W>,
    pending: BTreeMap<GroupKey, Chunk>,
    max_rows: u64,
    max_bytes: u64,
}

impl<W: std::io::Write> Merger<W> {
    fn write(&mut self, message: &LogMsg) -> Result<(), String> {
        self.encoder
            .append(message)
            .map(|_| ())
            .map_err(|e| e.to_string())
    }

    fn write_chunk(&mut self, store: &StoreId, chunk: &Chunk) -> Result<(), String> {
        let arrow = chunk.to_arrow_msg().map_err(|e| e.to_string())?;
        self.write(&LogMsg::ArrowMsg(store.clone(), arrow))
    }

    /// Adds a chunk: merged into its group's pending one while that stays under the thresholds,
    /// otherwise the pending one is written and this one takes its place.
    fn push(&mut self, store: &StoreId, chunk: Chunk) -> Result<(), String> {
        if chunk.is_static() {
            // Static data is logged once; it stays as it is.
            return self.write_chunk(store, &chunk);
        }
        let key = (
            store.clone(),
            chunk.entity_path().to_string(),
            chunk.timelines().keys().map(|t| t.to_string()).collect(),
        );
        let Some(pending) = self.pending.remove(&key) else {
            self.pending.insert(key, chunk);
            return Ok(());
        };
        let fits = (pending.num_rows() + chunk.num_rows()) as u64 <= self.max_rows
            && pending.heap_size_bytes() + chunk.heap_size_bytes() <= self.max_bytes
            && pending.concatenable(&chunk);
        let merged = if fits {
            Chunk::concat_and_sort(&pending, &chunk).ok()
        } else {
            None
        };
        match merged {
            Some(m) => {
                self.pending.insert(key, m);
            }
            None => {
                self.write_chunk(store, &pending)?;
                self.pending.insert(key, chunk);
            }
        }
        Ok(())
    }

    /// Writes every group's pending chunk.
    fn flush_all(&mut self) -> Result<(), String> {
        for ((store, _, _), chunk) in std::mem::take(&mut self.pending) {
            self.write_chunk(&store, &chunk)?;
        }
        Ok(())
    }
}

/// Rewrites the recording in `owned` with its chunks compacted, and replaces it. On any error
/// the original file is left as it was and the temporary file removed.
pub fn compact(owned: &mut OwnedFile) -> Result<Compacted, String> {
    let path = owned.path.clone();
    let before_bytes = std::fs::metadata(&path).map_err(|e| e.to_string())?.len();
    let dir = path.parent().unwrap_or(std::path::Path::new(""));
    let mut temp = create_temp(dir).map_err(|e| e.to_string())?;
    let written = write_compacted(&path, temp.file())
        .and_then(|()| temp.file().metadata().map_err(|e| e.to_string()));
    let after_bytes = match written {
        Ok(meta) => meta.len(),
        Err(e) => {
            temp.remove();
            return Err(e);
        }
    };
    owned.replace_with(temp).map_err(|(e, temp)| {
        temp.remove();
        e
    })?;
    Ok(Compacted {
        before_bytes,
        after_bytes,
    })
}

/// Streams the recording at `path` into `out`, compacted.
fn write_compacted(path: &std::path::Path, out: &mut std::fs::File) -> Result<(), String> {
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let decoder =
        DecoderApp::decode_eager(std::io::BufReader::new(file)).map_err(|e| e.to_string())?;
    let writer =
        std::io::BufWriter::with_capacity(1 << 20, out.try_clone().map_err(|e| e.to_string())?);
    let encoder = Encoder::new_eager(
        rerun::external::re_build_info::CrateVersion::LOCAL,
        rerun::external::re_log_encoding::rrd::EncodingOptions::PROTOBUF_COMPRESSED,
        writer,
    )
    .map_err(|e| e.to_string())?;
    let config = ChunkStoreConfig::DEFAULT;
    let mut merger = Merger {
        encoder,
        pending: BTreeMap::new(),
        max_rows: config.chunk_max_rows,
        max_bytes: config.chunk_max_bytes,
    };
    let mut stores: BTreeSet<StoreId> = BTreeSet::new();
    let mut commands: Vec<LogMsg> = vec![];
    for message in decoder {
        let message = message.map_err(|e| e.to_string())?;
        match message {
            LogMsg::SetStoreInfo(ref info) => {
                if stores.insert(info.info.store_id.clone()) {
                    merger.write(&message)?;
                }
            }
            LogMsg::ArrowMsg(ref id, ref arrow) => {
                if !stores.contains(id) {
                    return Err(format!("a chunk of {id:?} before its store's info"));
                }
                let chunk = Chunk::from_arrow_msg(arrow).map_err(|e| e.to_string())?;
                merger.push(id, chunk)?;
            }
            // The blueprint is activated only once all of it is there: the commands go last.
            LogMsg::BlueprintActivationCommand(_) => commands.push(message),
        }
    }
    merger.flush_all()?;
    for c in &commands {
        merger.write(c)?;
    }
    let mut encoder = merger.encoder;
    encoder.finish().map_err(|e| e.to_string())?;
    let mut writer = encoder.into_inner().map_err(|e| e.to_string())?;
    writer.flush().map_err(|e| e.to_string())?;
    drop(writer);
    out.sync_all().map_err(|e| e.to_string())
}
