//! The live stream to a Rerun viewer (`--connect`), kept from ever holding up the run or its
//! file.
//!
//! Rerun's gRPC sink blocks its caller when the viewer stops reading (a full HTTP/2 window, a
//! viewer frozen with SIGSTOP), and dropping it waits for a flush with no time limit. Inside the
//! recording stream's sinks that would stall the file as well. So the gRPC sink lives on a thread
//! of its own behind a bounded queue: the recording's sink only ever *offers* a message to that
//! queue and never waits. A viewer that stops taking data for [`STALL_LIMIT`] is told about
//! (the messages meanwhile are dropped, the file keeps all of them) and is streamed to again once
//! it catches up. A viewer that goes away (killed, closed) is looked for again every
//! [`RECONNECT_EVERY`]; when one answers at the address again, the recording's static part (store
//! info, blueprint, fish outline) is sent first, then the live data from there on.

use super::writer::Notices;
use rerun::external::re_log_types::{LogMsg, StoreKind};
use rerun::sink::{GrpcSink, LogSink, SinkFlushError};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender, TrySendError, sync_channel};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Messages waiting for the viewer: several seconds of a session's chunks.
pub const QUEUE_CAPACITY: usize = 512;
/// A viewer that takes nothing for this long is reported as stalled.
pub const STALL_LIMIT: Duration = Duration::from_secs(5);
/// How often a viewer that went away is looked for again.
pub const RECONNECT_EVERY: Duration = Duration::from_secs(2);

enum ToViewer {
    Message(LogMsg),
    /// The run is over: hand the viewer what came before, close the stream properly (the
    /// viewer sees it end, as when Rerun's own sink is dropped), acknowledge, and stop.
    Close(SyncSender<()>),
}

/// What the recording side and the viewer's thread both see.
struct Shared {
    url: String,
    notices: Notices,
    /// Since when offers have found the queue full.
    full_since: Mutex<Option<Instant>>,
    stall_reported: AtomicBool,
    dropped: AtomicU64,
}

impl Shared {
    fn tell(&self, text: String) {
        self.notices.push(text);
    }
}

/// The recording stream's sink for the viewer: offers messages, never waits.
pub struct ViewerSink {
    queue: SyncSender<ToViewer>,
    shared: Arc<Shared>,
}

/// The writer's handle on the viewer's stream, for the end of the run.
#[derive(Clone)]
pub struct ViewerLink {
    queue: SyncSender<ToViewer>,
    shared: Arc<Shared>,
}

/// Starts the viewer's thread for `uri` (at `address`, `HOST:PORT`) and returns the sink to give
/// the recording stream and the link the writer finishes with.
pub fn start(
    uri: rerun::external::re_uri::ProxyUri,
    url: &str,
    address: String,
    notices: Notices,
) -> std::io::Result<(ViewerSink, ViewerLink)> {
    let (queue, receiver) = sync_channel(QUEUE_CAPACITY);
    let shared = Arc::new(Shared {
        url: url.to_string(),
        notices,
        full_since: Mutex::new(None),
        stall_reported: AtomicBool::new(false),
        dropped: AtomicU64::new(0),
    });
    let thread_shared = shared.clone();
    std::thread::Builder::new()
        .name("rerun-viewer".into())
        .spawn(move || forward(uri, &address, receiver, &thread_shared))?;
    Ok((
        ViewerSink {
            queue: queue.clone(),
            shared: shared.clone(),
        },
        ViewerLink { queue, shared },
    ))
}

impl LogSink for ViewerSink {
    fn send(&self, msg: LogMsg) {
        let s = &self.shared;
        match self.queue.try_send(ToViewer::Message(msg)) {
            Ok(()) => {
                let was_full = s.full_since.lock().map(|mut f| f.take()).ok().flatten();
                if was_full.is_some() && s.stall_reported.swap(false, Ordering::Relaxed) {
                    s.tell(format!(
                        "viewer at {} caught up: streaming again ({} messages it missed are in \
                         the file)",
                        s.url,
                        s.dropped.load(Ordering::Relaxed)
                    ));
                }
            }
            Err(TrySendError::Full(_)) => {
                s.dropped.fetch_add(1, Ordering::Relaxed);
                let since = s
                    .full_since
                    .lock()
                    .map(|mut f| *f.get_or_insert_with(Instant::now))
                    .unwrap_or_else(|_| Instant::now());
                if since.elapsed() >= STALL_LIMIT && !s.stall_reported.swap(true, Ordering::Relaxed)
                {
                    s.tell(format!(
                        "viewer at {} has taken nothing for {} s: its live stream is paused, \
                         the recording goes on (it resumes if the viewer catches up)",
                        s.url,
                        STALL_LIMIT.as_secs()
                    ));
                }
            }
            Err(TrySendError::Disconnected(_)) => {}
        }
    }

    /// The live stream is best effort: nothing waits for the viewer here (see
    /// [`ViewerLink::finish`] for the end of the run).
    fn flush_blocking(&self, _timeout: Duration) -> Result<(), SinkFlushError> {
        Ok(())
    }
}

impl ViewerLink {
    /// Waits at most `limit` for the viewer to take what is queued and for its stream to close:
    /// at the end of the run, so that a viewer that keeps up sees it all and sees it end. A
    /// stalled viewer costs at most `limit` (its thread is left to the process's end).
    pub fn finish(&self, limit: Duration) {
        let (ack, acked) = sync_channel(1);
        let deadline = Instant::now() + limit;
        let mut flush = ToViewer::Close(ack);
        loop {
            match self.queue.try_send(flush) {
                Ok(()) => break,
                Err(TrySendError::Full(f)) if Instant::now() < deadline => {
                    flush = f;
                    std::thread::sleep(Duration::from_millis(20));
                }
                Err(_) => return self.missed_the_end(),
            }
        }
        if acked
            .recv_timeout(deadline.saturating_duration_since(Instant::now()))
            .is_err()
        {
            self.missed_the_end();
        }
    }

    fn missed_the_end(&self) {
        self.shared.tell(format!(
            "viewer at {} did not take the end of the stream in time; the file has all of it",
            self.shared.url
        ));
    }
}

/// Whether a message belongs to what a newly connected viewer needs first: the stores' info, the
/// blueprint, and the recording's static data.
fn is_static_part(msg: &LogMsg) -> bool {
    match msg {
        LogMsg::SetStoreInfo(_) | LogMsg::BlueprintActivationCommand(_) => true,
        LogMsg::ArrowMsg(store, arrow) => {
            store.kind() == StoreKind::Blueprint
                || rerun::log::Chunk::from_arrow_msg(arrow).is_ok_and(|c| c.is_static())
        }
    }
}

/// Whether something listens at `address` (`HOST:PORT`).
pub fn reachable(address: &str) -> bool {
    std::net::ToSocketAddrs::to_socket_addrs(address)
        .ok()
        .and_then(|mut a| a.next())
        .is_some_and(|a| {
            std::net::TcpStream::connect_timeout(&a, Duration::from_millis(500)).is_ok()
        })
}

fn disconnected(sink: &GrpcSink) -> bool {
    matches!(
        sink.status(),
        rerun::sink::GrpcSinkConnectionState::Disconnected(_)
    )
}

/// The viewer's thread: hands messages to the gRPC sink, and reconnects to a viewer that went
/// away once one answers again.
fn forward(
    uri: rerun::external::re_uri::ProxyUri,
    address: &str,
    receiver: Receiver<ToViewer>,
    shared: &Shared,
) {
    let mut static_part: Vec<LogMsg> = vec![];
    // Connected only once something listens there: a sink still connecting would take 100
    // messages, then block.
    let mut sink: Option<GrpcSink> = None;
    let mut next_look = Instant::now();
    let mut connected_before = false;
    loop {
        let item = match receiver.recv_timeout(Duration::from_millis(500)) {
            Ok(item) => Some(item),
            Err(RecvTimeoutError::Timeout) => None,
            Err(RecvTimeoutError::Disconnected) => break,
        };
        if let Some(ToViewer::Message(m)) = &item
            && is_static_part(m)
        {
            static_part.push(m.clone());
        }
        if sink.as_ref().is_some_and(disconnected) {
            // Dropping a disconnected sink returns at once (its flush fails fast).
            sink = None;
            next_look = Instant::now() + RECONNECT_EVERY;
            shared.tell(format!(
                "viewer at {} went away; the recording goes on, and streams again when a viewer \
                 answers there",
                shared.url
            ));
        }
        if sink.is_none() && Instant::now() >= next_look {
            if reachable(address) {
                let s = GrpcSink::new(uri.clone());
                for m in &static_part {
                    s.send(m.clone());
                }
                sink = Some(s);
                if connected_before {
                    shared.tell(format!("viewer at {} is back: streaming again", shared.url));
                }
                connected_before = true;
            } else {
                next_look = Instant::now() + RECONNECT_EVERY;
            }
        }
        match item {
            Some(ToViewer::Message(m)) => {
                if let Some(s) = &sink {
                    s.send(m);
                }
            }
            Some(ToViewer::Close(ack)) => {
                // Dropping Rerun's sink flushes it and ends the stream; a frozen viewer keeps
                // this thread here, never the run (the writer waits only so long).
                drop(sink);
                let _ = ack.send(());
                return;
            }
            None => {}
        }
    }
}
