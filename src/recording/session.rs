//! A run's recording from start to finish: the one way every command opens, feeds and closes
//! one. A run faster than real time writes every record (the run waits for the writer when it is
//! behind); a real-time run never waits, and counts what it drops.

use super::writer::{Recorder, RecorderHandle, RecordingError, RecordingTarget};
use super::{Record, StaticInfo};
use crate::sim::SwimReport;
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
    /// The section-6 report, if the run reached its window.
    pub report: Option<&'a SwimReport>,
}

/// What finishing gave.
#[derive(Clone, Debug, PartialEq)]
pub struct Finished {
    /// The file written, if the run recorded.
    pub path: Option<PathBuf>,
    /// Records dropped because the writer fell behind.
    pub dropped: u64,
}

impl Finished {
    /// What to tell the user when records were dropped.
    pub fn dropped_warning(&self) -> Option<String> {
        (self.dropped > 0).then(|| {
            format!(
                "recording: {} records dropped because the writer fell behind",
                self.dropped
            )
        })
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
            if let Some(r) = end.report {
                self.log.log(Record::Metrics {
                    tick: end.tick,
                    time_s: end.time_s,
                    report: Box::new(r.clone()),
                });
            }
            self.log.log(Record::Dropped {
                tick: end.tick,
                time_s: end.time_s,
                count: self.log.dropped(),
            });
        }
        drop(self.log);
        let path = self.recorder.path.clone();
        let dropped = self.recorder.finish();
        Finished { path, dropped }
    }
}
