//! The recording thread and the handle the rest of the program logs through.

use super::output_file::{Existing, OwnedFile, PathRefused};
use super::records::{Record, StaticInfo};
use super::schema;
use super::viewer_stream::{self, ViewerLink};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender, TrySendError, sync_channel};
use std::sync::{Arc, Mutex};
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
    #[error(transparent)]
    Refused(#[from] PathRefused),
    #[error(
        "--connect {url}: {cause} (give a viewer's URL, e.g. {})",
        rerun::DEFAULT_CONNECT_URL
    )]
    Viewer { url: String, cause: String },
}

/// Things the operator should know that happen inside the recording (a viewer that stalled or
/// went away, leftovers cleaned up): the live interface shows them in its event log, headless
/// runs print them. Shared between the writer's threads and whoever reports them.
#[derive(Clone, Debug, Default)]
pub struct Notices(Arc<Mutex<Vec<String>>>);

impl Notices {
    pub fn push(&self, text: String) {
        if let Ok(mut n) = self.0.lock() {
            n.push(text);
        }
    }

    /// What was said since the last call.
    pub fn take(&self) -> Vec<String> {
        self.0
            .lock()
            .map(|mut n| std::mem::take(&mut *n))
            .unwrap_or_default()
    }
}

/// Writes the first bytes of a recording to the new file and syncs them, so that a full disk
/// (`/dev/full`'s kind of failure) is refused at the start, with the reason, rather than by a
/// writer thread that can only complain in the background.
fn check_writable(owned: &mut OwnedFile) -> std::io::Result<()> {
    use std::io::Write as _;
    let file = owned.file();
    file.write_all(&rerun_magic())?;
    file.flush()?;
    file.sync_data()
}

/// The first bytes of every recording.
fn rerun_magic() -> [u8; 4] {
    *b"RRF2"
}

/// Where a recording goes.
#[derive(Clone, Debug, PartialEq)]
pub enum RecordingTarget {
    /// A file, and optionally live to a Rerun viewer (`rerun`) at a
    /// `rerun+http://HOST:PORT/proxy` URL.
    File {
        path: RecordingPath,
        viewer_url: Option<String>,
    },
    None,
}

/// Which file a recording is written to.
#[derive(Clone, Debug, PartialEq)]
pub enum RecordingPath {
    /// `--record PATH`: a new file there; what is already there is refused, but for a regular
    /// file with [`Existing::Replace`] (`--force`).
    Given { path: PathBuf, existing: Existing },
    /// The default: `dir/stem.rrd`, else `dir/stem-2.rrd`, ... (a name no other run has).
    New { dir: PathBuf, stem: String },
}

impl RecordingTarget {
    /// A new file at `path` (refused if anything is there).
    pub fn file(path: impl Into<PathBuf>) -> Self {
        Self::File {
            path: RecordingPath::Given {
                path: path.into(),
                existing: Existing::Refuse,
            },
            viewer_url: None,
        }
    }
}

impl RecordingPath {
    /// The directory the file goes in.
    fn dir(&self) -> PathBuf {
        match self {
            RecordingPath::Given { path, .. } => path
                .parent()
                .filter(|d| !d.as_os_str().is_empty())
                .map_or_else(|| PathBuf::from("."), Path::to_path_buf),
            RecordingPath::New { dir, .. } => dir.clone(),
        }
    }

    /// Creates the file (and its directory).
    fn create(&self) -> Result<OwnedFile, RecordingError> {
        let dir = self.dir();
        std::fs::create_dir_all(&dir).map_err(|e| RecordingError::Directory {
            path: dir.clone(),
            cause: e.to_string(),
        })?;
        Ok(match self {
            RecordingPath::Given { path, existing } => OwnedFile::create(path, *existing)?,
            RecordingPath::New { dir, stem } => OwnedFile::create_unique(dir, stem, "rrd")?,
        })
    }
}

/// `logs/YYYYmmdd-HHMMSS-<backend>.rrd` (then `-2`, `-3`, ... for runs started within the same
/// second), the time in UTC so that names sort the same on every machine.
pub fn default_recording_path(logs_dir: &Path, backend: &str) -> RecordingPath {
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs() as i64)
        .unwrap_or(0);
    RecordingPath::New {
        dir: logs_dir.to_path_buf(),
        stem: format!("{}-{backend}", utc_stamp(now)),
    }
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
    notices: Notices,
}

impl RecorderHandle {
    /// A handle that records nothing (`--no-record`).
    pub fn disabled() -> Self {
        Self {
            sender: None,
            dropped: Arc::new(AtomicU64::new(0)),
            delivery: Delivery::DropWhenBehind,
            notices: Notices::default(),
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

    /// What the recording had to say since the last call (see [`Notices`]).
    pub fn take_notices(&self) -> Vec<String> {
        self.notices.take()
    }
}

/// Owns the writer thread; finishing it writes everything queued and closes the file.
pub struct Recorder {
    handle: RecorderHandle,
    thread: Option<JoinHandle<()>>,
    /// The file this run created and holds locked until it is finished.
    file: Option<OwnedFile>,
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
        let (plan, viewer_url) = match target {
            RecordingTarget::None => {
                return Ok(Self {
                    handle: RecorderHandle::disabled(),
                    thread: None,
                    file: None,
                    path: None,
                });
            }
            RecordingTarget::File { path, viewer_url } => (path, viewer_url),
        };
        let notices = Notices::default();
        let viewer = match viewer_url {
            Some(url) => viewer_target(url)?,
            None => None,
        };
        let mut owned = plan.create()?;
        let path = owned.path.clone();
        let open_error = |e: &dyn std::fmt::Display| RecordingError::Open {
            path: path.clone(),
            cause: e.to_string(),
        };
        if let Err(e) = check_writable(&mut owned) {
            owned.remove();
            return Err(open_error(&e));
        }
        let dir = plan.dir();
        let removed = super::output_file::remove_stale_leftovers(&dir);
        if !removed.is_empty() {
            notices.push(format!(
                "removed {} temporary file(s) that interrupted compactions left in {}: {}",
                removed.len(),
                dir.display(),
                removed
                    .iter()
                    .filter_map(|p| p.file_name())
                    .map(|n| n.to_string_lossy().into_owned())
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
        // Rows are batched into chunks over the whole flush interval rather than the SDK's
        // default 200 ms: every chunk carries its own schema, so fewer, longer chunks make the
        // file several times smaller, and the interval still bounds what a crash can lose.
        let builder = rerun::RecordingStreamBuilder::new("robofish").batcher_config(
            rerun::log::ChunkBatcherConfig {
                flush_tick: FLUSH_INTERVAL,
                ..rerun::log::ChunkBatcherConfig::DEFAULT
            },
        );
        // No footer while the run goes: Rerun's footer keeps every chunk's metadata in memory
        // until the end (about 130 MB an hour at 50 Hz, rerun-io/rerun#12623). The compaction
        // at the end writes the file again with its footer.
        let file_sink = rerun::sink::FileSink::with_options(
            &path,
            rerun::sink::FileSinkOptions {
                write_footer: false,
            },
        )
        .map_err(|e| open_error(&e))?;
        let (rec, viewer) = match viewer {
            Some((uri, url, address)) => {
                let (sink, link) = viewer_stream::start(uri, &url, address, notices.clone())
                    .map_err(|e| open_error(&e))?;
                let rec = builder.buffered().map_err(|e| open_error(&e))?;
                rec.set_sink(Box::new(rerun::sink::MultiSink::new(vec![
                    Box::new(file_sink),
                    Box::new(sink),
                ])));
                (rec, Some(link))
            }
            None => {
                let rec = builder
                    .set_sinks((file_sink,))
                    .map_err(|e| open_error(&e))?;
                (rec, None)
            }
        };
        // Our own timelines carry the times; the SDK's automatic log_time would add 8 bytes to
        // every row for nothing.
        rec.set_log_time_enabled(false);
        let (sender, receiver) = sync_channel(QUEUE_CAPACITY);
        let dropped = Arc::new(AtomicU64::new(0));
        let thread_notices = notices.clone();
        let thread = std::thread::Builder::new()
            .name("rerun-writer".into())
            .spawn(move || write_loop(rec, info, receiver, viewer, &thread_notices))
            .map_err(|e| open_error(&e))?;
        Ok(Self {
            handle: RecorderHandle {
                sender: Some(sender),
                dropped,
                delivery,
                notices,
            },
            thread: Some(thread),
            file: Some(owned),
            path: Some(path),
        })
    }

    pub fn handle(&self) -> RecorderHandle {
        self.handle.clone()
    }

    /// Stops taking records, writes what is queued, closes the file and compacts it. Returns how
    /// many records were dropped over the whole recording and what there is to tell about the
    /// file (the caller prints it once the terminal is its own again).
    pub fn finish(mut self) -> (u64, Vec<String>) {
        let notes = self.close();
        (self.handle.dropped(), notes)
    }

    fn close(&mut self) -> Vec<String> {
        if let Some(sender) = self.handle.sender.take() {
            // Blocking is right here: the run is over and the queue must drain into the file.
            let _ = sender.send(Message::Finish);
        }
        let mut notes = vec![];
        if let Some(t) = self.thread.take() {
            let _ = t.join();
            // The stream is closed and the file finished: merge its small chunks.
            if let Some(file) = &mut self.file {
                notes.extend(compact_finished(file));
            }
        }
        self.file = None;
        notes.extend(self.handle.notices.take());
        notes
    }
}

/// Compacts a finished recording, or says why not and what state the file is in.
fn compact_finished(file: &mut OwnedFile) -> Option<String> {
    let path = file.path.display().to_string();
    if !file.still_ours() {
        return Some(format!(
            "recording: {path} was removed or replaced during the run; what is there now was \
             left as it is"
        ));
    }
    let e = super::compact::compact(file).err()?;
    let scanned = std::fs::File::open(&file.path).and_then(|mut f| {
        let len = f.metadata()?.len();
        super::framing::scan(&mut f, len)
    });
    // As written (before compaction) a file has every record but no end-of-stream marker and
    // footer: those are the compaction's to write.
    let state = match scanned {
        Ok(Ok(scan)) if scan.finished && scan.damage.is_none() => "is complete".to_string(),
        Ok(Ok(scan))
            if matches!(&scan.damage, Some(super::framing::Damage::CutShort { offset, .. })
                if *offset == std::fs::metadata(&file.path).map_or(0, |m| m.len())) =>
        {
            "holds every record, but without the end-of-stream marker and footer that the \
             compaction writes (readable as a file cut short at its very end)"
                .to_string()
        }
        Ok(Ok(scan)) => match scan.damage {
            Some(d) => format!("is damaged ({d})"),
            None => "is not finished".to_string(),
        },
        Ok(Err(_)) => "is not a readable recording".to_string(),
        Err(e) => format!("cannot be read back ({e})"),
    };
    Some(format!(
        "recording: {path} {state} but could not be compacted: {e}"
    ))
}

/// The live stream's address, checked before the run starts. A malformed URL is an error; a
/// viewer that does not answer yet is a warning, and the stream starts once one does.
#[allow(clippy::type_complexity)]
fn viewer_target(
    url: &str,
) -> Result<Option<(rerun::external::re_uri::ProxyUri, String, String)>, RecordingError> {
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
    if !viewer_stream::reachable(&address) {
        use std::io::Write as _;
        let _ = writeln!(
            std::io::stderr(),
            "recording: no Rerun viewer answers at {url} (start one with `rerun`); recording to \
             the file, and streaming once a viewer answers there"
        );
    }
    Ok(Some((uri, url.to_string(), address)))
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
        use std::io::Write as _;
        let mut err = std::io::stderr();
        for note in self.close() {
            // Never a panic here: this may run while one unwinds (a second would abort), or
            // after the terminal went away.
            let _ = writeln!(err, "{note}");
        }
    }
}

fn write_loop(
    rec: rerun::RecordingStream,
    info: StaticInfo,
    receiver: Receiver<Message>,
    viewer: Option<ViewerLink>,
    notices: &Notices,
) {
    let mut writer = schema::SchemaWriter::new(info);
    if let Err(e) = writer.log_static(&rec) {
        notices.push(format!("recording: {e}"));
    }
    let mut last_flush = std::time::Instant::now();
    // Runs until told to finish, or until every handle is gone.
    loop {
        match receiver.recv_timeout(FLUSH_INTERVAL) {
            Ok(Message::Record(record)) => {
                if let Err(e) = writer.log(&rec, &record) {
                    notices.push(format!("recording: {e}"));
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
        notices.push(format!("recording: {e}"));
    }
    // The file's sink writes everything; the viewer's never waits (its own thread does).
    let _ = rec.flush_blocking();
    if let Some(v) = viewer {
        v.finish(VIEWER_END_WAIT);
    }
}

/// How long the end of a run waits for a live viewer to take the last of the stream.
pub const VIEWER_END_WAIT: std::time::Duration = std::time::Duration::from_secs(3);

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
