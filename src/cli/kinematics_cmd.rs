//! `robofish kinematics`: the body wave a fish swam, from a track of three or more points
//! along its midline (any format `track import` reads, or a run's recording the track was
//! imported into), as a table, a CSV and an SVG of the envelope. From a run, each figure
//! stands beside what was commanded and what the simulator predicts for that command.

use super::UsageError;
use super::output::outln;
use super::output::write_out;
use super::track_args::TrackSourceArgs;
use crate::model::Param;
use crate::model::wave::BodyWave;
use crate::tracks::kinematics::{
    BeatFigures, Kinematics, KinematicsOptions, analyse, beat_spread_hz, per_beat,
};
use crate::tracks::prediction::simulated_track;
use crate::tracks::run_log::{RunLog, value_at};
use crate::tracks::wave_view::wave_recording;
use clap::Args;
use std::path::PathBuf;

#[derive(Clone, Debug, Args)]
pub struct KinematicsArgs {
    /// The track: robofish's track CSV, a tracker's file (as `track import` reads it), or a
    /// run's recording with a track imported into it (`track import --to`)
    pub file: PathBuf,
    #[command(flatten)]
    pub source: TrackSourceArgs,
    /// The part of the track analysed, seconds: `T0,T1` [default: all of it]
    #[arg(long, value_name = "T0,T1")]
    pub window: Option<String>,
    /// The body length BL, metres [default: the tracked midline's length]
    #[arg(long, value_name = "M")]
    pub body_length: Option<f64>,
    /// Where the wave's envelope starts, metres behind the first point [default: a run's joint
    /// 1, the head's length behind the nose; 0 for a track alone]
    #[arg(long, value_name = "M")]
    pub wave_origin: Option<f64>,
    /// Also write the figures and each point's wave to this CSV (a new file)
    #[arg(short, long, value_name = "FILE.csv")]
    pub out: Option<PathBuf>,
    /// Also draw the envelope along the body (measured, fitted, commanded, predicted) to this
    /// SVG (a new file)
    #[arg(long, value_name = "FILE.svg")]
    pub svg: Option<PathBuf>,
    /// Also cut the window into tail beats: each beat's figures printed and written to this
    /// CSV (a new file)
    #[arg(long, value_name = "FILE.csv")]
    pub beats: Option<PathBuf>,
    /// Also write the body wave as a Rerun recording (a new file): the midline over time in the
    /// path's frame with the fitted sinusoids, each point's lateral motion, and the envelope
    /// against the commanded one and the simulator's
    #[arg(long, value_name = "FILE.rrd")]
    pub record: Option<PathBuf>,
    /// Overwrite files already at --out, --svg, --beats and --record
    #[arg(long)]
    pub force: bool,
}

/// What a run commanded over the window, and the simulator's fish swum at it.
struct FromRun {
    /// None when the recording lacks the parameters or the fish file.
    commanded: Option<Commanded>,
    predicted: Option<Kinematics>,
    notes: Vec<String>,
}

/// The command's own figures.
struct Commanded {
    frequency_hz: f64,
    tail_amplitude_bl: f64,
    wavelength_m: f64,
    c1: f64,
    c2: f64,
}

fn is_recording(path: &std::path::Path) -> bool {
    use std::io::Read as _;
    let mut magic = [0u8; 4];
    std::fs::File::open(path)
        .and_then(|mut f| f.read_exact(&mut magic))
        .is_ok()
        && &magic == b"RRF2"
}

pub fn run(a: KinematicsArgs) -> anyhow::Result<()> {
    let window_s = match a.window.as_deref() {
        None => None,
        Some(text) => {
            let times: Vec<Option<f64>> = text
                .split(',')
                .map(|t| t.trim().parse::<f64>().ok().filter(|t| t.is_finite()))
                .collect();
            match times.as_slice() {
                [Some(t0), Some(t1)] if t1 > t0 => Some((*t0, *t1)),
                _ => {
                    return Err(UsageError(format!(
                        "--window {text}: two times in seconds, T0,T1, the first before the \
                         second"
                    ))
                    .into());
                }
            }
        }
    };
    if let Some(b) = a.body_length
        && !(b.is_finite() && (0.001..=100.0).contains(&b))
    {
        return Err(UsageError(format!(
            "--body-length {}: a body length in metres, from 0.001 to 100",
            crate::config::error::number(b)
        ))
        .into());
    }
    if let Some(w) = a.wave_origin
        && !(w.is_finite() && (0.0..=100.0).contains(&w))
    {
        return Err(UsageError(format!(
            "--wave-origin {}: metres behind the first point, from 0 to 100",
            crate::config::error::number(w)
        ))
        .into());
    }
    // Every output against every input and each other, before any is written.
    super::file_roles::FileRoles::new()
        .reads("FILE", &a.file)
        .reads_if("--tank", a.source.tank.as_deref())
        .writes_if("--out", a.out.as_deref())
        .writes_if("--svg", a.svg.as_deref())
        .writes_if("--beats", a.beats.as_deref())
        .writes_if("--record", a.record.as_deref())
        .check(a.force)?;
    let run = if is_recording(&a.file) {
        Some(RunLog::read(&a.file).map_err(|e| UsageError(e.to_string()))?)
    } else {
        None
    };
    let track = match &run {
        Some(run) => {
            let track = run.imported_track().ok_or_else(|| {
                let camera = run
                    .data
                    .entities()
                    .contains(&format!("/{}", crate::recording::entities::MEASURED_HEAD));
                let why = if camera {
                    " (its camera measured the head's and the tail's markers only: a body wave \
                     needs three or more points along the midline)"
                } else {
                    ""
                };
                UsageError(format!(
                    "{}: the recording holds no imported track (measured/track/...){why}: \
                     import one with `robofish track import TRACK --to {}`",
                    a.file.display(),
                    a.file.display()
                ))
            })?;
            outln!(
                "{}: the track imported into the run, {} frames, points {}",
                a.file.display(),
                track.frames.len(),
                track.point_names.join(", ")
            );
            track
        }
        None => {
            let read = a.source.read(&a.file)?;
            outln!("{}", read.summary(&a.file));
            read.track
        }
    };
    let fish = run
        .as_ref()
        .and_then(|r| r.fish_file.as_ref())
        .map(|f| &f.fish);
    let options = KinematicsOptions {
        window_s,
        body_length_m: a.body_length.or(fish.map(|f| f.body_length_m())),
        wave_origin_m: a
            .wave_origin
            .or(fish.map(|f| f.links[0].length_m))
            .unwrap_or(0.0),
        frequency_hz: None,
    };
    let mut k = super::progress::spinner_after_a_second(
        &format!("the body wave of {} frames", track.frames.len()),
        || analyse(&track, &options),
    )
    .map_err(|e| UsageError(format!("{}: {e}", a.file.display())))?;
    // The beats, for how much the beat wanders (and for --beats).
    let beats = super::progress::spinner_after_a_second("the tail beats", || {
        per_beat(&track, &options, &k)
    });
    k.frequency_spread_hz = beat_spread_hz(&beats);
    let from_run = run.as_ref().map(|r| from_run(r, &k, &options));
    outln!("{}", table(&k, from_run.as_ref()));
    if let Some(out) = &a.out {
        write_out(out, a.force, csv(&k, from_run.as_ref()).as_bytes(), "--out")?;
        outln!("written to {}", out.display());
    }
    if let Some(beats_csv) = &a.beats {
        let (table, csv) = beats_text(&beats);
        outln!("{table}");
        write_out(beats_csv, a.force, csv.as_bytes(), "--beats")?;
        outln!("{} beats written to {}", beats.len(), beats_csv.display());
    }
    if let Some(rrd) = &a.record {
        let commanded = from_run
            .as_ref()
            .and_then(|r| r.commanded.as_ref())
            .map(|c| (c.c1, c.c2));
        let predicted = from_run.as_ref().and_then(|r| r.predicted.as_ref());
        let report = format!("```\n{}\n```", table(&k, from_run.as_ref()));
        let wave = wave_recording(&track, &k, commanded, predicted, report);
        write_recording(rrd, a.force, &wave)?;
        outln!("the body wave recorded to {}", rrd.display());
    }
    if let Some(svg) = &a.svg {
        let text =
            envelope_svg(&k, from_run.as_ref()).map_err(|e| UsageError(format!("--svg: {e}")))?;
        write_out(svg, a.force, text.as_bytes(), "--svg")?;
        outln!("envelope drawn to {}", svg.display());
    }
    Ok(())
}

/// The command over the window and the simulator's fish swum at it (from rest, settled, then
/// sampled at 100 Hz for as long as the window and analysed the same way).
fn from_run(run: &RunLog, k: &Kinematics, options: &KinematicsOptions) -> FromRun {
    let mut notes = vec![];
    let (t0, t1) = k.window_s;
    let Some(settings) = run.mean_applied(t0, t1) else {
        notes.push("the run's parameters or fish file are not in the recording".into());
        return FromRun {
            commanded: None,
            predicted: None,
            notes,
        };
    };
    let fish = &run
        .fish_file
        .as_ref()
        .expect("mean_applied needs the fish file")
        .fish;
    for p in [Param::Frequency, Param::Amplitude, Param::Wavelength] {
        let series = &run.applied[p.index()];
        let values: Vec<f64> = series
            .iter()
            .filter(|(t, _)| *t >= t0 && *t <= t1)
            .map(|(_, v)| *v)
            .chain(value_at(series, t0))
            .collect();
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if hi - lo > 0.01 * hi.abs().max(1e-9) {
            notes.push(format!(
                "the {} changed over the window ({lo:.3} to {hi:.3} {}): the commanded and \
                 predicted figures are for its mean; a --window where it holds compares like \
                 with like",
                p.long_name(),
                p.unit()
            ));
        }
    }
    let [_, l1, l2] = fish.links.map(|l| l.length_m);
    let wave = BodyWave::of_settings(fish.body_length_m(), l1 + l2, &settings);
    let commanded = Commanded {
        frequency_hz: settings.frequency_hz,
        tail_amplitude_bl: settings.tail_amplitude_bl,
        wavelength_m: settings.wavelength_m,
        c1: wave.c1,
        c2: wave.c2,
    };
    let span = (t1 - t0).max(4.0 / settings.frequency_hz.max(0.1));
    let predicted = match simulated_track(fish, &settings, 20.0, span, 100.0)
        .map_err(|e| e.to_string())
        .and_then(|track| {
            analyse(
                &track,
                &KinematicsOptions {
                    window_s: None,
                    ..options.clone()
                },
            )
            .map_err(|e| e.to_string())
        }) {
        Ok(p) => Some(p),
        Err(e) => {
            notes.push(format!("the simulator's prediction failed: {e}"));
            None
        }
    };
    FromRun {
        commanded: Some(commanded),
        predicted,
        notes,
    }
}

/// The figures, each with its unit (absent ones as `-`).
fn figures(k: &Kinematics) -> Vec<(&'static str, Option<f64>, &'static str)> {
    vec![
        ("tail-beat frequency", Some(k.frequency_hz), "Hz"),
        (
            "  its resolution 1/T",
            Some(k.frequency_resolution_hz),
            "Hz",
        ),
        ("  its standard error", Some(k.frequency_sigma_hz), "Hz"),
        ("  beat-to-beat spread", k.frequency_spread_hz, "Hz"),
        ("tail beats", Some(k.beats), ""),
        ("speed", Some(k.speed_m_s), "m/s"),
        ("speed", Some(k.speed_bl_s()), "BL/s"),
        ("tail amplitude", Some(k.tail_amplitude_bl()), "BL"),
        ("envelope c1", Some(k.c1), ""),
        ("envelope c2", Some(k.c2), ""),
        ("  envelope residual", Some(k.envelope_residual_bl), "BL"),
        ("wavelength", k.wavelength_m, "m"),
        ("wave speed c", k.wave_speed_m_s(), "m/s"),
        ("slip U/c", k.slip(), ""),
        ("Strouhal", k.strouhal(), ""),
        ("stride", Some(k.stride_bl()), "BL"),
        (
            "head yaw amplitude",
            Some(k.head_yaw_amplitude_rad.to_degrees()),
            "deg",
        ),
        ("Lighthill efficiency", k.lighthill_efficiency(), ""),
        ("body length", Some(k.body_length_m), "m"),
    ]
}

/// The command's value of a figure, by its name in [`figures`].
fn commanded_figure(c: &Commanded, name: &str, unit: &str) -> Option<f64> {
    let v = match (name, unit) {
        ("tail-beat frequency", _) => c.frequency_hz,
        ("tail amplitude", _) => c.tail_amplitude_bl,
        ("envelope c1", _) => c.c1,
        ("envelope c2", _) => c.c2,
        ("wavelength", _) => c.wavelength_m,
        ("wave speed c", _) => c.wavelength_m * c.frequency_hz,
        _ => return None,
    };
    v.is_finite().then_some(v)
}

fn cell(v: Option<f64>) -> String {
    v.map_or("-".to_string(), |v| format!("{v:.4}"))
}

fn table(k: &Kinematics, run: Option<&FromRun>) -> String {
    let mut out = format!(
        "window {:.2} to {:.2} s, {} frames ({} with a point missing, left out)\n",
        k.window_s.0, k.window_s.1, k.frames_used, k.frames_incomplete
    );
    let predicted = run.and_then(|r| r.predicted.as_ref()).map(figures);
    if run.is_some() {
        out.push_str(&format!(
            "  {:<24} {:>10} {:>10} {:>10}\n",
            "", "measured", "commanded", "simulator"
        ));
    }
    for (i, (name, value, unit)) in figures(k).into_iter().enumerate() {
        match run {
            None => out.push_str(&format!("  {name:<24} {:>10} {unit}\n", cell(value))),
            Some(r) => {
                let commanded = r
                    .commanded
                    .as_ref()
                    .and_then(|c| commanded_figure(c, name.trim(), unit));
                let sim = predicted.as_ref().and_then(|p| p[i].1);
                out.push_str(&format!(
                    "  {name:<24} {:>10} {:>10} {:>10} {unit}\n",
                    cell(value),
                    cell(commanded),
                    cell(sim)
                ));
            }
        }
    }
    if k.lighthill_efficiency().is_some_and(|e| e > 1.0) {
        out.push_str("  (U > c: Lighthill's efficiency is outside the theory)\n");
    }
    out.push_str("  point            s (m)   amplitude (m)   phase (rad)   residual (m)\n");
    for p in &k.points {
        out.push_str(&format!(
            "  {:<14} {:>7.3} {:>15.4} {:>13.3} {:>14.4}\n",
            p.name, p.s_m, p.amplitude_m, p.phase_rad, p.residual_m
        ));
    }
    for w in &k.warnings {
        out.push_str(&format!("note: {w}\n"));
    }
    for n in run.iter().flat_map(|r| &r.notes) {
        out.push_str(&format!("note: {n}\n"));
    }
    if run.is_some_and(|r| r.predicted.is_some()) {
        out.push_str(
            "the simulator: the run's fish file at the mean command, swum from rest, settled \
             for 20 s, its true midline analysed as the track\n",
        );
    }
    out.trim_end().to_string()
}

fn csv(k: &Kinematics, run: Option<&FromRun>) -> String {
    let mut out = String::from("figure,value,commanded,simulator,unit\n");
    let predicted = run.and_then(|r| r.predicted.as_ref()).map(figures);
    // A figure that is not a number (a standard error of a tail that does not move) is left
    // empty, as a figure that does not apply: never NaN or inf in a result file.
    let number = |v: Option<f64>| {
        v.filter(|v| v.is_finite())
            .map_or(String::new(), |v| format!("{v}"))
    };
    for (i, (name, value, unit)) in figures(k).into_iter().enumerate() {
        let commanded = run
            .and_then(|r| r.commanded.as_ref())
            .and_then(|c| commanded_figure(c, name.trim(), unit));
        let sim = predicted.as_ref().and_then(|p| p[i].1);
        out.push_str(&format!(
            "{},{},{},{},{unit}\n",
            name.trim(),
            number(value),
            number(commanded),
            number(sim)
        ));
    }
    for p in &k.points {
        let (s, a, ph) = (Some(p.s_m), Some(p.amplitude_m), Some(p.phase_rad));
        out.push_str(&format!("{} s,{},,,m\n", p.name, number(s)));
        out.push_str(&format!("{} amplitude,{},,,m\n", p.name, number(a)));
        out.push_str(&format!("{} phase,{},,,rad\n", p.name, number(ph)));
    }
    out
}

/// The envelope along the body: each point's measured amplitude, the fitted `c1 x + c2 x^2`,
/// and from a run the commanded envelope and the simulator's points.
fn envelope_svg(k: &Kinematics, run: Option<&FromRun>) -> Result<String, String> {
    use plotters::prelude::*;
    let bl = k.body_length_m;
    let x_of = |s_m: f64| s_m / bl;
    let measured: Vec<(f64, f64)> = k
        .points
        .iter()
        .map(|p| (x_of(p.s_m), p.amplitude_m / bl))
        .collect();
    let x_max = measured.iter().map(|p| p.0).fold(0.0, f64::max).max(0.1) * 1.05;
    let fitted = |c1: f64, c2: f64| -> Vec<(f64, f64)> {
        // From the wave's origin on: ahead of it the envelope is not defined.
        let from = k.wave_origin_m / bl;
        (0..=60)
            .map(|i| {
                let x = from + (x_max - from) * i as f64 / 60.0;
                let u = x - from;
                (x, c1 * u + c2 * u * u)
            })
            .collect()
    };
    // Name, points, colour, drawn as points (else as a line).
    type Series = (String, Vec<(f64, f64)>, RGBColor, bool);
    let mut series: Vec<Series> = vec![
        (
            "measured points".into(),
            measured.clone(),
            RGBColor(40, 170, 70),
            true,
        ),
        (
            "fitted c1 x + c2 x^2".into(),
            fitted(k.c1, k.c2),
            RGBColor(40, 170, 70),
            false,
        ),
    ];
    if let Some(r) = run {
        if let Some(c) = &r.commanded {
            series.push((
                "commanded".into(),
                fitted(c.c1, c.c2),
                RGBColor(76, 154, 255),
                false,
            ));
        }
        if let Some(p) = &r.predicted {
            let pts = p
                .points
                .iter()
                .map(|q| (q.s_m / p.body_length_m, q.amplitude_m / p.body_length_m))
                .collect();
            series.push(("simulator".into(), pts, RGBColor(150, 150, 150), true));
        }
    }
    let y_max = series
        .iter()
        .flat_map(|s| s.1.iter().map(|p| p.1))
        .fold(0.0, f64::max)
        .max(0.01)
        * 1.15;
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, (800, 500)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let mut chart = ChartBuilder::on(&root)
            .caption("Lateral envelope along the body", ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..x_max, 0.0..y_max)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("distance behind the nose, s / BL")
            .y_desc("amplitude / BL")
            .draw()
            .map_err(|e| e.to_string())?;
        for (i, (name, points, color, as_points)) in series.into_iter().enumerate() {
            let filled = i == 0;
            let style = color.stroke_width(2);
            if as_points {
                // The measured points filled, the simulator's as rings around them.
                let (radius, style) = if filled {
                    (5, style.filled())
                } else {
                    (8, style)
                };
                chart
                    .draw_series(points.iter().map(|p| Circle::new(*p, radius, style)))
                    .map_err(|e| e.to_string())?
                    .label(name)
                    .legend(move |(x, y)| Circle::new((x + 10, y), radius, style));
            } else {
                chart
                    .draw_series(LineSeries::new(points, style))
                    .map_err(|e| e.to_string())?
                    .label(name)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            }
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperLeft)
            .draw()
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(text)
}

/// The beats as a table and as CSV.
fn beats_text(beats: &[BeatFigures]) -> (String, String) {
    let mut table = String::from(
        "  beat   from (s)    to (s)   f (Hz)  U (m/s)  tail (BL)  lambda (m)  yaw (deg)     St\n",
    );
    let mut csv = String::from(
        "beat,from_s,to_s,frequency_hz,speed_m_s,tail_amplitude_bl,wavelength_m,\
         head_yaw_amplitude_deg,strouhal\n",
    );
    let opt = |v: Option<f64>, width: usize| {
        v.map_or(format!("{:>width$}", "-"), |v| format!("{v:>width$.3}"))
    };
    for (i, b) in beats.iter().enumerate() {
        table.push_str(&format!(
            "  {:>4} {:>10.3} {:>9.3} {:>8.3} {:>8.3} {:>10.4} {} {:>10.2} {}\n",
            i + 1,
            b.window_s.0,
            b.window_s.1,
            b.frequency_hz,
            b.speed_m_s,
            b.tail_amplitude_bl,
            opt(b.wavelength_m, 11),
            b.head_yaw_amplitude_rad.to_degrees(),
            opt(b.strouhal, 6),
        ));
        let cell = |v: Option<f64>| {
            v.filter(|v| v.is_finite())
                .map_or(String::new(), |v| format!("{v}"))
        };
        csv.push_str(&format!(
            "{},{},{},{},{},{},{},{},{}\n",
            i + 1,
            cell(Some(b.window_s.0)),
            cell(Some(b.window_s.1)),
            cell(Some(b.frequency_hz)),
            cell(Some(b.speed_m_s)),
            cell(Some(b.tail_amplitude_bl)),
            cell(b.wavelength_m),
            cell(Some(b.head_yaw_amplitude_rad.to_degrees())),
            cell(b.strouhal)
        ));
    }
    (table.trim_end().to_string(), csv)
}

/// Writes the wave's recording to `path`: a new file (or, with `force`, in place of a regular
/// file there), refused if it is a device, a FIFO, a link or a directory.
fn write_recording(
    path: &std::path::Path,
    force: bool,
    wave: &crate::recording::wave_recording::WaveRecording,
) -> Result<(), UsageError> {
    use crate::recording::output_file::OwnedFile;
    let existing = crate::recording::Existing::forced(force);
    let mut owned =
        OwnedFile::create(path, existing).map_err(|e| UsageError(format!("--record: {e}")))?;
    if let Err(e) = crate::recording::wave_recording::write(wave, owned.file()) {
        owned.remove();
        return Err(UsageError(format!("--record {}: {e}", path.display())));
    }
    Ok(())
}
