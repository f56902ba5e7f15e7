//! A run's recording from start to finish: the one way every command opens, feeds and closes
//! one. A run faster than real time writes every record (the run waits for the writer when it is
//! behind); a real-time run never waits, and counts what it drops.

use super::writer::{Recorder, RecorderHandle, RecordingError, RecordingTarget};
use super::{Record, StaticInfo};
use crate::sim::ClosingReport;
use std::path::PathBuf;

/// How the run that feeds the recording is paced.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pace {
    /// The control loop in real time: a record that finds the writer behind is dropped.
    RealTime,
    /// A headless run: every record is written.
    FasterThanRealTime,
}

/// Where a headless run ended, for the recording's closing records.
#[derive(Clone, Copy, Debug)]
pub struct RunEnd<'a> {
    pub tick: u64,
    pub time_s: f64,
    /// The section-6 report, or how far the run was from one.
    pub report: &'a ClosingReport,
}

/// What finishing gave.
#[derive(Clone, Debug, PartialEq)]
pub struct Finished {
    /// The file written, if the run recorded.
    pub path: Option<PathBuf>,
    /// Records dropped because the writer fell behind.
    pub dropped: u64,
    /// What there is to tell about the file and the live stream (printed by the caller, once
    /// the terminal is its own again).
    pub notes: Vec<String>,
}

impl Finished {
    /// What to tell the user: the notes, and a count of records dropped, if any were.
    pub fn warnings(&self) -> Vec<String> {
        let mut out = self.notes.clone();
        if self.dropped > 0 {
            out.push(format!(
                "recording: {} records dropped because the writer fell behind",
                self.dropped
            ));
        }
        out
    }

    /// Prints [`Self::warnings`] to standard error (never failing: a closed terminal takes
    /// nothing, and that is no reason to stop).
    pub fn print_warnings(&self) {
        use std::io::Write as _;
        let mut err = std::io::stderr();
        for w in self.warnings() {
            let _ = writeln!(err, "{w}");
        }
    }
}

pub struct RecordingSession {
    recorder: Recorder,
    log: RecorderHandle,
}

impl RecordingSession {
    /// Opens `target` (or nothing, for `RecordingTarget::None`) and writes its static part.
    pub fn start(
        target: &RecordingTarget,
        info: StaticInfo,
        pace: Pace,
    ) -> Result<Self, RecordingError> {
        let recorder = match pace {
            Pace::RealTime => Recorder::start(target, info)?,
            Pace::FasterThanRealTime => Recorder::start_lossless(target, info)?,
        };
        Ok(Self {
            log: recorder.handle(),
            recorder,
        })
    }

    /// A handle for another thread (the control loop) to feed it.
    pub fn handle(&self) -> RecorderHandle {
        self.recorder.handle()
    }

    /// Where it is written.
    pub fn path(&self) -> Option<PathBuf> {
        self.recorder.path.clone()
    }

    pub fn log(&self, record: Record) {
        self.log.log(record);
    }

    /// Ends the recording. A headless run gives its `end`: the closing report and the count of
    /// dropped records are written first (the real-time loop writes its own count as it stops).
    /// Then everything queued is written and the file finished.
    pub fn finish(self, end: Option<RunEnd>) -> Finished {
        if let Some(end) = end {
            self.log
                .log(Record::closing(end.tick, end.time_s, end.report));
            self.log.log(Record::Dropped {
                tick: end.tick,
                time_s: end.time_s,
                count: self.log.dropped(),
            });
        }
        drop(self.log);
        let path = self.recorder.path.clone();
        let (dropped, notes) = self.recorder.finish();
        Finished {
            path,
            dropped,
            notes,
        }
    }
}
