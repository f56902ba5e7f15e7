//! The runs as the fit saw them, for the recording `identify` writes: the head's measured path
//! and, through each window, where the refitted and the original coefficients swim it from
//! the window's measured start.

use super::coefficients::Candidate;
use super::run_data::RunData;
use super::shooting::{Swimmer, windows};
use crate::model::Vec2;

/// A path: `(time on the run's timeline (s), head (m))`.
pub type Path = Vec<(f64, Vec2)>;

/// One run's measured head and the two predictions of each window.
#[derive(Clone, Debug)]
pub struct PredictedRun {
    pub name: String,
    /// A run the fit did not see.
    pub held_out: bool,
    pub measured: Path,
    /// Per window, `[refitted, original]`, from the window's start to its end.
    pub windows: Vec<[Path; 2]>,
}

/// `runs` (fitted) and `held` (held out), each cut into `window_s` windows and swum by
/// `fitted` and by `original`. A window either model cannot swim is left out.
pub fn predicted_runs(
    fitted: &Candidate,
    original: &Candidate,
    runs: &[RunData],
    held: &[RunData],
    window_s: f64,
) -> Vec<PredictedRun> {
    let every: Vec<&RunData> = runs.iter().chain(held).collect();
    let Ok(swimmer) = Swimmer::new(original, runs) else {
        return Vec::new();
    };
    every
        .iter()
        .enumerate()
        .map(|(k, run)| {
            let one = std::slice::from_ref(*run);
            let measured: Path = run.measured.iter().map(|p| (p.time_s, p.head_m)).collect();
            let windows = windows(one, window_s)
                .iter()
                .filter_map(|w| {
                    let m = &run.measured;
                    let swum = |c: &Candidate| -> Option<Path> {
                        let poses = swimmer.swim(c, run, w)?;
                        Some(
                            std::iter::once((m[w.first].time_s, w.start.head_m))
                                .chain(
                                    m[w.first + 1..=w.last]
                                        .iter()
                                        .zip(poses)
                                        .map(|(p, (head, _))| (p.time_s, head)),
                                )
                                .collect(),
                        )
                    };
                    Some([swum(fitted)?, swum(original)?])
                })
                .collect();
            PredictedRun {
                name: run.name.clone(),
                held_out: k >= runs.len(),
                measured,
                windows,
            }
        })
        .collect()
}

/// The distance of each predicted point from the measured head at the same frame, window after
/// window (each but its start, which is the next window's end): `(time (s), error (m))` for
/// the prediction `which` (0 refitted, 1 original).
pub fn errors(run: &PredictedRun, which: usize) -> Vec<(f64, f64)> {
    let at: std::collections::HashMap<u64, Vec2> = run
        .measured
        .iter()
        .map(|(t, p)| (t.to_bits(), *p))
        .collect();
    run.windows
        .iter()
        .flat_map(|w| w[which].iter().skip(1))
        .filter_map(|(t, p)| Some((*t, (p - at.get(&t.to_bits())?).norm())))
        .collect()
}

/// The recording of `runs` with `report_markdown` beside them.
pub fn recording(
    runs: &[PredictedRun],
    report_markdown: String,
) -> crate::recording::fit_recording::FitRecording {
    use crate::recording::fit_recording::{FitRecording, FitRun};
    let xy = |p: &Vec2| [p.x, p.y];
    let mut extent = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    for (_, p) in runs.iter().flat_map(|r| &r.measured) {
        extent = [
            extent[0].min(p.x),
            extent[1].max(p.x),
            extent[2].min(p.y),
            extent[3].max(p.y),
        ];
    }
    if !extent[0].is_finite() {
        extent = [-1.0, 1.0, -1.0, 1.0];
    }
    FitRecording {
        runs: runs
            .iter()
            .map(|r| {
                let strips = |which: usize| -> Vec<Vec<[f64; 2]>> {
                    r.windows
                        .iter()
                        .map(|w| w[which].iter().map(|(_, p)| xy(p)).collect())
                        .collect()
                };
                FitRun {
                    name: r.name.clone(),
                    held_out: r.held_out,
                    measured_m: r.measured.iter().map(|(t, p)| (*t, xy(p))).collect(),
                    refitted_m: strips(0),
                    original_m: strips(1),
                    refitted_error_m: errors(r, 0),
                    original_error_m: errors(r, 1),
                }
            })
            .collect(),
        report_markdown,
        extent_m: extent,
    }
}
