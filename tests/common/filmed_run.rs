//! A run swum by the simulator with its recording written as `robofish sim` writes one, and
//! its true three-link midline filmed like a camera: on a clock offset from the run's and
//! drifting, with noise, as robofish's track CSV. The truth of the alignment and kinematics
//! tests (tests/track_align.rs) and of the viewer's picture of an imported track.

use rand::{Rng, SeedableRng};
use robofish::config::FishFile;
use robofish::model::{FishModel, HydroModel, ServoModel, StepInputs, SwimSettings, Vec2};
use robofish::recording::records::{PhysicsRecord, SAFETY_ARMED};
use robofish::recording::writer::Recorder;
use robofish::recording::{Record, RecordingTarget, StaticInfo, TickRecord};
use robofish::sim::simulation::Simulation;
use std::path::Path;

pub const DT_S: f64 = 1e-3;
const TICK_EVERY: usize = 20;

/// What the simulated run was: each millisecond's midline and centre of mass.
pub struct Truth {
    pub time_s: Vec<f64>,
    pub outline_m: Vec<[Vec2; 4]>,
    pub centre_m: Vec<Vec2>,
}

impl Truth {
    /// The midline at run time `t`, linearly between milliseconds (at rest before the run).
    pub fn outline_at(&self, t: f64) -> [Vec2; 4] {
        let u = (t - self.time_s[0]) / DT_S;
        if u <= 0.0 {
            return self.outline_m[0];
        }
        let i = (u.floor() as usize).min(self.time_s.len() - 2);
        let s = (u - i as f64).min(1.0);
        let (a, b) = (self.outline_m[i], self.outline_m[i + 1]);
        [0, 1, 2, 3].map(|k| a[k] + (b[k] - a[k]) * s)
    }

    pub fn centre_at(&self, t: f64) -> Vec2 {
        let i = (((t - self.time_s[0]) / DT_S).round() as usize).min(self.time_s.len() - 1);
        self.centre_m[i]
    }
}

/// The run's tail-beat frequency at `t`: `steps` is `(from_s, hz)`, in order.
pub fn frequency_at(steps: &[(f64, f64)], t: f64) -> f64 {
    steps
        .iter()
        .rev()
        .find(|(from, _)| t >= *from)
        .map_or(steps[0].1, |s| s.1)
}

/// Swims the run and writes its recording to `rrd`, as a run of `robofish sim` logs it.
pub fn swim(rrd: &Path, steps: &[(f64, f64)], duration_s: f64) -> Truth {
    swim_steered(rrd, steps, &[], duration_s, ServoModel::Lag)
}

/// [`swim`] with the servo model given and the steering stepped too: `steering` is `(from_s,
/// degrees)`, in order (none: straight).
pub fn swim_steered(
    rrd: &Path,
    steps: &[(f64, f64)],
    steering: &[(f64, f64)],
    duration_s: f64,
    servo: ServoModel,
) -> Truth {
    let file = FishFile::prototype();
    let fish = file.fish.clone();
    let settings = SwimSettings::defaults(&fish);
    let model = FishModel::new(fish.clone(), HydroModel::Lighthill, servo);
    let mut sim = Simulation::new(model, settings.shape(), DT_S).unwrap();
    let info = StaticInfo {
        version: "test".into(),
        backend: "sim".into(),
        command_line: "tests/track_align.rs".into(),
        fish_file_text: file.text.clone(),
        fish_file_path: file.path.display().to_string(),
        body_length_m: fish.body_length_m(),
        link_lengths_m: fish.links.map(|l| l.length_m),
        joint_limit_rad: fish.joint_limit_rad,
        tick_rate_hz: 1.0 / (DT_S * TICK_EVERY as f64),
        floor_m: None,
        camera_video: false,
    };
    let recorder = Recorder::start_lossless(&RecordingTarget::file(rrd), info).unwrap();
    let handle = recorder.handle();
    let mut truth = Truth {
        time_s: vec![],
        outline_m: vec![],
        centre_m: vec![],
    };
    let n = (duration_s / DT_S).round() as usize;
    for step in 0..=n {
        let t = step as f64 * DT_S;
        let f = frequency_at(steps, t);
        let steer_deg = if steering.is_empty() {
            0.0
        } else {
            frequency_at(steering, t)
        };
        let s = sim.step(&StepInputs::gait(f, steer_deg.to_radians()));
        truth.time_s.push(s.time_s);
        truth.outline_m.push(s.chain.outline_world_m());
        truth.centre_m.push(s.centre_of_mass_m);
        if step % TICK_EVERY == 0 {
            let mut applied = settings;
            applied.frequency_hz = f;
            applied.steering_rad = steer_deg.to_radians();
            handle.log(Record::Tick(TickRecord {
                tick: (step / TICK_EVERY) as u64,
                time_s: s.time_s,
                unix_time_s: None,
                target: applied,
                applied,
                safety_code: SAFETY_ARMED,
                joint_command_rad: s.joint_command_rad,
                joint_rad: s.joint_rad,
                pulse_us: [1500.0; 2],
                physics: Some(PhysicsRecord::from_sample(&s)),
                link: None,
            }));
        }
    }
    recorder.finish();
    truth
}

/// robofish's track CSV's header line: the frame, its time and the midline's four points.
pub fn track_csv_header() -> String {
    let mut text = String::from("frame,time_s");
    for n in ["nose", "joint1", "joint2", "tail_tip"] {
        text.push_str(&format!(",{n}_x_m,{n}_y_m"));
    }
    text.push('\n');
    text
}

/// A standard normal draw (Box-Muller).
pub fn normal(rng: &mut rand::rngs::StdRng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The camera's track: frames at `fps` on the video's clock (`t_run = offset + (1 + drift)
/// t_video`) from `video_from_s` to `video_to_s` of run time, each point with `noise_m` of
/// noise, as robofish's track CSV; `mirror` flips y (an image whose axis was not flipped).
#[allow(clippy::too_many_arguments)]
pub fn film(
    truth: &Truth,
    csv: &Path,
    fps: f64,
    offset_s: f64,
    drift_ppm: f64,
    run_span_s: (f64, f64),
    noise_m: f64,
    seed: u64,
    mirror: bool,
) {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let mut text = track_csv_header();
    let rate = 1.0 + drift_ppm * 1e-6;
    let first = ((run_span_s.0 - offset_s) / rate * fps).ceil() as i64;
    let last = ((run_span_s.1 - offset_s) / rate * fps).floor() as i64;
    for k in first..=last {
        let t_video = k as f64 / fps;
        let t_run = offset_s + rate * t_video;
        let outline = truth.outline_at(t_run);
        text.push_str(&format!("{},{t_video:.6}", k - first));
        for p in outline {
            let x = p.x + noise_m * normal(&mut rng);
            let y = p.y + noise_m * normal(&mut rng);
            let y = if mirror { -y } else { y };
            text.push_str(&format!(",{x:.6},{y:.6}"));
        }
        text.push('\n');
    }
    // The video's frame k is at k / fps: the file's first frame is not at 0 (a clip of a
    // longer video), so its times say where it is.
    std::fs::write(csv, text).unwrap();
}

/// `+1.2345 s ± 0.0012 s` and `drift +100 ± 3 ppm` from the import's report: the offset, its
/// standard error, the drift and its standard error.
pub fn reported_offset(stdout: &str) -> (f64, f64, f64, f64) {
    let line = stdout
        .lines()
        .find(|l| l.starts_with("offset "))
        .unwrap_or_else(|| panic!("no offset reported:\n{stdout}"));
    let words: Vec<&str> = line.split_whitespace().collect();
    let offset: f64 = words[1].parse().unwrap();
    let sigma: f64 = words[4].parse().unwrap();
    let drift_at = words.iter().position(|w| *w == "drift").unwrap();
    let drift: f64 = words[drift_at + 1].parse().unwrap();
    let drift_sigma: f64 = words[drift_at + 3].parse().unwrap();
    (offset, sigma, drift, drift_sigma)
}

/// A run as `identify` takes one: 1 Hz for 8 s then 0.7 Hz, 16 s in all (below the TBF where
/// the servo runs out of torque, so that the recording's lag servo and the fit's
/// torque-limited one swim alike), its midline filmed at 30 fps with 1 mm of noise over
/// `span_s` of run time and imported into it with `track import --to --offset 0`: the
/// `NAME.measured.rrd` beside `NAME.rrd` in `dir`.
pub fn measured_run(dir: &Path, name: &str, span_s: (f64, f64)) -> std::path::PathBuf {
    let rrd = dir.join(format!("{name}.rrd"));
    let truth = swim(&rrd, &[(0.0, 1.0), (8.0, 0.7)], 16.0);
    let csv = dir.join(format!("{name}.csv"));
    film(&truth, &csv, 30.0, 0.0, 0.0, span_s, 1e-3, 7, false);
    import_into(dir, &csv, &rrd)
}

/// `track` imported into the run `run` with `robofish track import --to --offset 0` (the
/// video's clock taken as the run's), checked to succeed: the copy's path, `NAME.measured.rrd`
/// beside `NAME.rrd`.
pub fn import_into(dir: &Path, track: &Path, run: &Path) -> std::path::PathBuf {
    let o = super::robofish_in(
        dir,
        &[
            "track",
            "import",
            track.to_str().unwrap(),
            "--to",
            run.to_str().unwrap(),
            "--offset",
            "0",
        ],
    );
    assert!(o.status.success(), "{}", super::output_text(&o));
    let stem = run.file_stem().unwrap().to_string_lossy();
    run.with_file_name(format!("{stem}.measured.rrd"))
}
