//! The terminal's input, read on a thread of its own and handed over a channel, so that the
//! interface can take everything that is waiting in one turn.
//!
//! Crossterm's default event source registers the terminal with an edge-triggered epoll and
//! returns as soon as it has parsed one event, leaving the rest of a long burst (a paste, a
//! storm of keys) unread until the next key arrives. With its `use-dev-tty` source, which polls
//! level-triggered, a blocking reader sees every byte as soon as it is there.

use crossterm::event::Event;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;
use tokio::sync::mpsc::{UnboundedReceiver, UnboundedSender, unbounded_channel};

/// How often the reader looks at its stop flag while no input comes.
const STOP_CHECK: Duration = Duration::from_millis(100);

pub struct Input {
    pub events: UnboundedReceiver<std::io::Result<Event>>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl Input {
    pub fn start() -> std::io::Result<Self> {
        let (tx, events) = unbounded_channel();
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let thread = std::thread::Builder::new()
            .name("terminal-input".into())
            .spawn(move || read_loop(&tx, &flag))?;
        Ok(Self {
            events,
            stop,
            thread: Some(thread),
        })
    }

    /// Everything already waiting after `first`, up to `limit` events in all.
    pub fn drain(
        &mut self,
        first: std::io::Result<Event>,
        limit: usize,
    ) -> Vec<std::io::Result<Event>> {
        let mut batch = vec![first];
        while batch.len() < limit {
            match self.events.try_recv() {
                Ok(event) => batch.push(event),
                Err(_) => break,
            }
        }
        batch
    }
}

impl Drop for Input {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn read_loop(tx: &UnboundedSender<std::io::Result<Event>>, stop: &AtomicBool) {
    while !stop.load(Ordering::Relaxed) {
        match crossterm::event::poll(STOP_CHECK) {
            Ok(false) => {}
            Ok(true) => {
                let event = crossterm::event::read();
                let failed = event.is_err();
                if tx.send(event).is_err() || failed {
                    return;
                }
            }
            Err(e) => {
                let _ = tx.send(Err(e));
                return;
            }
        }
    }
}
