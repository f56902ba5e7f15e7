//! Compacting a finished recording: its many small chunks merged into few large ones.
//!
//! While a session runs, the writer flushes to disk every [`super::writer::FLUSH_INTERVAL`], so a
//! crash or a `kill -9` loses less than a second. But every flush writes one chunk per entity,
//! and every chunk carries its own Arrow schema (about 1.4 kB): at 50 Hz that overhead, not the
//! data, is most of the file. When the session ends cleanly the file is read back through
//! Rerun's decoder into Rerun's store with its compaction on (the viewer's own thresholds: 4096
//! rows or 384 kB a chunk), written again with Rerun's encoder beside it, and renamed over it.
//! A file that is cut short is never compacted (nothing ends it cleanly), and stays readable.

use rerun::external::re_log_encoding::{DecoderApp, Encoder};
use rerun::external::re_log_types::{LogMsg, StoreId};
use rerun::log::Chunk;
use rerun::{ChunkStore, ChunkStoreConfig};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

/// Sizes before and after, in bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Compacted {
    pub before_bytes: u64,
    pub after_bytes: u64,
}

/// Rewrites the recording at `path` with its chunks compacted. On any error the original file
/// is left as it was.
pub fn compact(path: &Path) -> Result<Compacted, String> {
    let before_bytes = std::fs::metadata(path).map_err(|e| e.to_string())?.len();
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let decoder =
        DecoderApp::decode_eager(std::io::BufReader::new(file)).map_err(|e| e.to_string())?;
    let mut infos: Vec<LogMsg> = vec![];
    let mut stores: BTreeMap<StoreId, ChunkStore> = BTreeMap::new();
    let mut commands: Vec<LogMsg> = vec![];
    for message in decoder {
        let message = message.map_err(|e| e.to_string())?;
        match message {
            LogMsg::SetStoreInfo(ref info) => {
                let id = info.info.store_id.clone();
                if !stores.contains_key(&id) {
                    stores.insert(id.clone(), ChunkStore::new(id, ChunkStoreConfig::DEFAULT));
                    infos.push(message);
                }
            }
            LogMsg::ArrowMsg(ref id, ref arrow) => {
                let chunk = Chunk::from_arrow_msg(arrow).map_err(|e| e.to_string())?;
                let store = stores
                    .get_mut(id)
                    .ok_or_else(|| format!("a chunk of {id:?} before its store's info"))?;
                store
                    .insert_chunk(&Arc::new(chunk))
                    .map_err(|e| e.to_string())?;
            }
            LogMsg::BlueprintActivationCommand(_) => commands.push(message),
        }
    }
    // The blueprint is activated only once all of it is there: the commands go last.
    let mut messages: Vec<LogMsg> = vec![];
    for info in infos {
        let LogMsg::SetStoreInfo(set) = &info else {
            continue;
        };
        let id = set.info.store_id.clone();
        messages.push(info);
        for chunk in stores[&id].iter_physical_chunks() {
            let arrow = chunk.to_arrow_msg().map_err(|e| e.to_string())?;
            messages.push(LogMsg::ArrowMsg(id.clone(), arrow));
        }
    }
    messages.extend(commands);
    let bytes = Encoder::encode(messages.iter().map(Ok)).map_err(|e| e.to_string())?;
    let tmp = path.with_extension("rrd.compacting");
    let written = (|| -> std::io::Result<()> {
        use std::io::Write as _;
        let mut out = std::fs::File::create(&tmp)?;
        out.write_all(&bytes)?;
        out.sync_all()
    })();
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(e.to_string());
    }
    std::fs::rename(&tmp, path).map_err(|e| e.to_string())?;
    let after_bytes = std::fs::metadata(path).map_err(|e| e.to_string())?.len();
    Ok(Compacted {
        before_bytes,
        after_bytes,
    })
}
