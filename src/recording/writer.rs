//! The recording thread and the handle the rest of the program logs through.

use super::records::{Record, StaticInfo};
use super::schema;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender, TrySendError, sync_channel};
use std::thread::JoinHandle;

/// Records waiting for the writer before new ones are dropped: a few seconds at the control rate.
pub const QUEUE_CAPACITY: usize = 4096;

/// A recording that cannot be written where it was asked for. The cause is part of the message
/// (not a separate source) so that it is said once.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    #[error("cannot create the recording directory {}: {cause}", path.display())]
    Directory { path: PathBuf, cause: String },
    #[error("cannot write the recording {}: {cause}", path.display())]
    Open { path: PathBuf, cause: String },
    #[error(
        "--connect {url}: {cause} (give a viewer's URL, e.g. {})",
        rerun::DEFAULT_CONNECT_URL
    )]
    Viewer { url: String, cause: String },
}

/// Opens `path` for writing and writes a few bytes before Rerun's sink takes over, so that a
/// directory, a read-only place or a full disk (`/dev/full`) is refused at the start, with the
/// reason, rather than by a writer thread that can only complain in the background.
fn check_writable(path: &Path) -> Result<(), RecordingError> {
    use std::io::Write as _;
    let error = |e: std::io::Error| RecordingError::Open {
        path: path.to_path_buf(),
        cause: if path.is_dir() {
            "it is a directory; give a file name ending in .rrd".into()
        } else {
            e.to_string()
        },
    };
    let mut file = std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .open(path)
        .map_err(error)?;
    file.write_all(&rerun_magic()).map_err(error)?;
    file.flush().map_err(error)?;
    file.sync_data().or_else(|e| {
        // Character devices and pipes cannot be synced; only a real failure counts.
        if e.kind() == std::io::ErrorKind::InvalidInput {
            Ok(())
        } else {
            Err(error(e))
        }
    })
}

/// The first bytes of every recording.
fn rerun_magic() -> [u8; 4] {
    *b"RRF2"
}

/// Where a recording goes.
#[derive(Clone, Debug, PartialEq)]
pub enum RecordingTarget {
    File(PathBuf),
    /// A file, and live to a Rerun viewer (`rerun`) at a `rerun+http://HOST:PORT/proxy` URL.
    FileAndViewer {
        path: PathBuf,
        url: String,
    },
    None,
}

/// `logs/YYYYmmdd-HHMMSS-<backend>.rrd`, the time in UTC so that names sort the same on every
/// machine.
pub fn default_recording_path(logs_dir: &Path, backend: &str) -> PathBuf {
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs() as i64)
        .unwrap_or(0);
    logs_dir.join(format!("{}-{backend}.rrd", utc_stamp(now)))
}

/// `YYYYmmdd-HHMMSS` of a Unix time, UTC (civil-from-days, Howard Hinnant's algorithm).
pub fn utc_stamp(unix_s: i64) -> String {
    let days = unix_s.div_euclid(86_400);
    let secs = unix_s.rem_euclid(86_400);
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}{month:02}{day:02}-{:02}{:02}{:02}",
        secs / 3600,
        secs / 60 % 60,
        secs % 60
    )
}

/// What travels to the writer thread.
#[allow(clippy::large_enum_variant)] // a record inline: see `Record::Tick`
enum Message {
    Record(Record),
    /// Write what is queued, close the file and stop, whatever handles are still alive.
    Finish,
}

/// What a handle does when the writer is behind.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Delivery {
    /// Drop the record and count it: a real-time loop must never wait on the disk.
    DropWhenBehind,
    /// Wait for the writer: a run faster than real time has no deadline, and its recording must
    /// be complete (and identical from run to run).
    Wait,
}

/// The sending side: cheap to clone. It blocks only with [`Delivery::Wait`].
#[derive(Clone)]
pub struct RecorderHandle {
    sender: Option<SyncSender<Message>>,
    dropped: Arc<AtomicU64>,
    delivery: Delivery,
}

impl RecorderHandle {
    /// A handle that records nothing (`--no-record`).
    pub fn disabled() -> Self {
        Self {
            sender: None,
            dropped: Arc::new(AtomicU64::new(0)),
            delivery: Delivery::DropWhenBehind,
        }
    }

    /// Queues a record. When the writer is behind, a real-time handle drops and counts it; a
    /// [`Delivery::Wait`] handle waits for room.
    pub fn log(&self, record: Record) {
        let Some(s) = &self.sender else { return };
        let delivered = match self.delivery {
            Delivery::Wait => s.send(Message::Record(record)).is_ok(),
            Delivery::DropWhenBehind => match s.try_send(Message::Record(record)) {
                Ok(()) => true,
                Err(TrySendError::Full(_)) | Err(TrySendError::Disconnected(_)) => false,
            },
        };
        if !delivered {
            self.dropped.fetch_add(1, Ordering::Relaxed);
        }
    }

    pub fn is_enabled(&self) -> bool {
        self.sender.is_some()
    }

    /// Records dropped so far because the writer was behind.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }
}

/// Owns the writer thread; finishing it writes everything queued and closes the file.
pub struct Recorder {
    handle: RecorderHandle,
    thread: Option<JoinHandle<()>>,
    pub path: Option<PathBuf>,
}

impl Recorder {
    /// Opens the target and starts the writer thread, for a real-time loop: records that find
    /// the writer behind are dropped and counted.
    pub fn start(target: &RecordingTarget, info: StaticInfo) -> Result<Self, RecordingError> {
        Self::start_with(target, info, Delivery::DropWhenBehind)
    }

    /// Opens the target for a run faster than real time: every record is written, the run
    /// waits for the writer when it is behind.
    pub fn start_lossless(
        target: &RecordingTarget,
        info: StaticInfo,
    ) -> Result<Self, RecordingError> {
        Self::start_with(target, info, Delivery::Wait)
    }

    fn start_with(
        target: &RecordingTarget,
        info: StaticInfo,
        delivery: Delivery,
    ) -> Result<Self, RecordingError> {
        let path = match target {
            RecordingTarget::None => {
                return Ok(Self {
                    handle: RecorderHandle::disabled(),
                    thread: None,
                    path: None,
                });
            }
            RecordingTarget::File(p) | RecordingTarget::FileAndViewer { path: p, .. } => p.clone(),
        };
        let viewer = match target {
            RecordingTarget::FileAndViewer { url, .. } => viewer_sink(url)?,
            _ => None,
        };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| RecordingError::Directory {
                path: dir.to_path_buf(),
                cause: e.to_string(),
            })?;
        }
        check_writable(&path)?;
        let open_error = |e: &dyn std::fmt::Display| RecordingError::Open {
            path: path.clone(),
            cause: e.to_string(),
        };
        // Rows are batched into chunks over the whole flush interval rather than the SDK's
        // default 200 ms: every chunk carries its own schema, so fewer, longer chunks make the
        // file several times smaller, and the interval still bounds what a crash can lose.
        let builder = rerun::RecordingStreamBuilder::new("robofish").batcher_config(
            rerun::log::ChunkBatcherConfig {
                flush_tick: FLUSH_INTERVAL,
                ..rerun::log::ChunkBatcherConfig::DEFAULT
            },
        );
        let streaming = viewer.is_some();
        let rec = match viewer {
            Some(grpc) => {
                let file = rerun::sink::FileSink::new(&path).map_err(|e| open_error(&e))?;
                builder.set_sinks((file, grpc))
            }
            None => builder.save(&path),
        }
        .map_err(|e| open_error(&e))?;
        // Our own timelines carry the times; the SDK's automatic log_time would add 8 bytes to
        // every row for nothing.
        rec.set_log_time_enabled(false);
        let (sender, receiver) = sync_channel(QUEUE_CAPACITY);
        let dropped = Arc::new(AtomicU64::new(0));
        let thread = std::thread::Builder::new()
            .name("rerun-writer".into())
            .spawn(move || write_loop(rec, info, receiver, streaming))
            .map_err(|e| open_error(&e))?;
        Ok(Self {
            handle: RecorderHandle {
                sender: Some(sender),
                dropped,
                delivery,
            },
            thread: Some(thread),
            path: Some(path),
        })
    }

    pub fn handle(&self) -> RecorderHandle {
        self.handle.clone()
    }

    /// Stops taking records, writes what is queued and closes the file. Returns how many records
    /// were dropped over the whole recording.
    pub fn finish(mut self) -> u64 {
        self.close()
    }

    fn close(&mut self) -> u64 {
        if let Some(sender) = self.handle.sender.take() {
            // Blocking is right here: the run is over and the queue must drain into the file.
            let _ = sender.send(Message::Finish);
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
            // The stream is closed and the file finished: merge its small chunks.
            if let Some(path) = &self.path
                && let Err(e) = super::compact::compact(path)
            {
                eprintln!(
                    "recording: {} is complete but could not be compacted: {e}",
                    path.display()
                );
            }
        }
        self.handle.dropped()
    }
}

/// The live stream to a viewer at `url`, checked before the run starts. A malformed URL is an
/// error; a viewer that does not answer is a warning, and the run records to its file alone (a
/// stream to nobody would only hold data in memory, and stall the writer at the end).
fn viewer_sink(url: &str) -> Result<Option<rerun::sink::GrpcSink>, RecordingError> {
    use rerun::external::re_uri::RedapUri;
    let bad = |why: String| RecordingError::Viewer {
        url: url.to_string(),
        cause: why,
    };
    let uri = match url.parse::<RedapUri>() {
        Ok(RedapUri::Proxy(uri)) => uri,
        Ok(_) => return Err(bad("not a viewer's proxy URL".into())),
        Err(e) => return Err(bad(e.to_string())),
    };
    let address = viewer_address(url).ok_or_else(|| bad("no host:port in it".into()))?;
    let reachable = std::net::ToSocketAddrs::to_socket_addrs(&address)
        .ok()
        .and_then(|mut a| a.next())
        .is_some_and(|a| {
            std::net::TcpStream::connect_timeout(&a, std::time::Duration::from_millis(500)).is_ok()
        });
    if !reachable {
        eprintln!(
            "recording: no Rerun viewer answers at {url} (start one with `rerun`); recording to the file only"
        );
        return Ok(None);
    }
    Ok(Some(rerun::sink::GrpcSink::new(uri)))
}

/// `HOST:PORT` of a `scheme://HOST:PORT/path` URL.
fn viewer_address(url: &str) -> Option<String> {
    let rest = url.split_once("://")?.1;
    let authority = rest.split('/').next()?;
    authority.contains(':').then(|| authority.to_string())
}

/// How old the newest data on disk may be: after a `kill -9` the file is readable up to the
/// last flush.
pub const FLUSH_INTERVAL: std::time::Duration = std::time::Duration::from_millis(800);

impl Drop for Recorder {
    /// A recorder dropped by an error return or a panic's unwinding still finalizes its file.
    fn drop(&mut self) {
        self.close();
    }
}

fn write_loop(
    rec: rerun::RecordingStream,
    info: StaticInfo,
    receiver: Receiver<Message>,
    streaming: bool,
) {
    let mut writer = schema::SchemaWriter::new(info);
    if let Err(e) = writer.log_static(&rec) {
        eprintln!("recording: {e}");
    }
    let mut last_flush = std::time::Instant::now();
    // Runs until told to finish, or until every handle is gone.
    loop {
        match receiver.recv_timeout(FLUSH_INTERVAL) {
            Ok(Message::Record(record)) => {
                if let Err(e) = writer.log(&rec, &record) {
                    eprintln!("recording: {e}");
                }
            }
            Ok(Message::Finish) | Err(RecvTimeoutError::Disconnected) => break,
            Err(RecvTimeoutError::Timeout) => {}
        }
        if last_flush.elapsed() >= FLUSH_INTERVAL {
            let _ = rec.flush_with_timeout(FLUSH_INTERVAL);
            last_flush = std::time::Instant::now();
        }
    }
    if let Err(e) = writer.finish(&rec) {
        eprintln!("recording: {e}");
    }
    if streaming {
        // Bounded: a viewer that went away mid-run must not hold the file's end hostage.
        let _ = rec.flush_with_timeout(std::time::Duration::from_secs(5));
    } else {
        let _ = rec.flush_blocking();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_stamps_are_calendar_dates() {
        assert_eq!(utc_stamp(0), "19700101-000000");
        assert_eq!(utc_stamp(1_797_223_765), "20261214-044925");
        assert_eq!(utc_stamp(951_782_400), "20000229-000000");
    }
}
