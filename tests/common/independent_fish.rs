//! A hidden fish swum by an independent implementation of docs/model.md
//! (`benches/reference/fish_swim.c`, carried from the NumPy reference, written from the page and
//! not from robofish's code), on the gait a robofish run applied tick by tick, and its midline
//! filmed as a camera on its own clock would film it: the truth of identify's recovery test.
//!
//! robofish's part is only what it does at the tank: the run's recording (the commands, the
//! parameters applied, the joints as its own fish file's servo drove them). The fish that
//! "really" swam is the independent one, with coefficients robofish is not told.

use super::filmed_run::{normal, track_csv_header};
use rand::SeedableRng;
use robofish::model::{Fish, Param, Vec2};
use robofish::tracks::run_log::{RunLog, value_at};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::OnceLock;

/// The independent model's step (s): a control tick is 3 steps and a 30 fps frame 5, so that
/// every change of the gait and every frame falls on a step.
pub const STEP_S: f64 = 1.0 / 150.0;
/// The camera's rate (frames a second) and its frames in steps.
pub const FPS: f64 = 30.0;
const FRAME_EVERY: usize = 5;

/// `benches/reference/fish_swim.c`, compiled once per test binary with the system's C compiler.
fn fish_swim() -> &'static Path {
    static BUILT: OnceLock<PathBuf> = OnceLock::new();
    BUILT.get_or_init(|| {
        let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/reference/fish_swim.c");
        let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fish_swim");
        let o = Command::new("cc")
            .args(["-O2", "-o"])
            .arg(&out)
            .arg(&source)
            .arg("-lm")
            .output()
            .expect("run cc (the C compiler comes with g++, which .ci/test-deps installs)");
        assert!(
            o.status.success(),
            "cc {}: {}",
            source.display(),
            String::from_utf8_lossy(&o.stderr)
        );
        out
    })
}

/// What the independent fish did: the gait's command at each tick (undelayed, as robofish
/// records the command sent) and the midline at each frame's true time.
pub struct IndependentSwim {
    pub commands: Vec<(f64, [f64; 2])>,
    /// True time (s) and the nose, joint 1, joint 2 and tail tip (m).
    pub frames: Vec<(f64, [Vec2; 4])>,
}

/// The applied gait of robofish's run `run` swum by `fish` (its water and servo; the body must
/// be the prototype's, which the C program holds) from rest at `start` (head centre, heading).
pub fn swim(fish: &Fish, run: &RunLog, start: (Vec2, f64)) -> IndependentSwim {
    let prototype = Fish::prototype();
    assert!(
        fish.links
            .iter()
            .zip(&prototype.links)
            .all(|(a, b)| a.length_m == b.length_m && a.mass_kg == b.mass_kg),
        "the independent model holds the prototype's body"
    );
    let series = |p: Param| &run.applied[p.index()];
    let at = |p: Param, t: f64| {
        value_at(series(p), t)
            .unwrap_or_else(|| panic!("{}: no {} logged by {t} s", run.path.display(), p.key()))
    };
    // The run starts at rest at 0; its first tick logs the first control period's end, and
    // each tick the parameters applied over the period it ends.
    let first = run.time_s[0];
    let mut input = format!(
        "fish {} {} {} {} {} {} {} {}\ngait {} {}\nstart {} {} {}\nstep {STEP_S:.17} {FRAME_EVERY}\n",
        fish.fluid.normal_drag,
        fish.fluid.tangential_drag,
        fish.fluid.added_mass_scale,
        fish.fluid.lighthill_scale,
        fish.servo.time_constant_s,
        fish.servo.max_rate_rad_s,
        fish.servo.stall_torque_n_m,
        fish.servo.dead_time_s,
        at(Param::Wavelength, first),
        at(Param::EnvelopeRatio, first),
        start.0.x,
        start.0.y,
        start.1,
    );
    // A run's closing record repeats its last tick's time: the ticks whose time rises.
    let mut last = 0.0;
    for &t in &run.time_s {
        if t <= last {
            continue;
        }
        last = t;
        for p in [Param::Wavelength, Param::EnvelopeRatio] {
            assert_eq!(
                at(p, t),
                at(p, first),
                "the independent model holds {}",
                p.key()
            );
        }
        input += &format!(
            "tick {t:.9} {} {} {}\n",
            at(Param::Frequency, t),
            at(Param::Amplitude, t),
            at(Param::Steering, t).to_radians()
        );
    }
    let mut child = Command::new(fish_swim())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run fish_swim");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let o = child.wait_with_output().unwrap();
    assert!(
        o.status.success(),
        "fish_swim: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let mut out = IndependentSwim {
        commands: vec![],
        frames: vec![],
    };
    for line in String::from_utf8(o.stdout).unwrap().lines() {
        let mut words = line.split_whitespace();
        let kind = words.next().unwrap();
        let v: Vec<f64> = words.map(|w| w.parse().unwrap()).collect();
        match kind {
            "c" => out.commands.push((v[0], [v[1], v[2]])),
            "f" => out.frames.push((
                v[0],
                [0, 1, 2, 3].map(|k| Vec2::new(v[1 + 2 * k], v[2 + 2 * k])),
            )),
            other => panic!("fish_swim wrote a line of kind {other:?}"),
        }
    }
    out
}

/// The swim filmed at [`FPS`] on the video's own clock, started `lead_frames` frames before
/// the run (the fish still at its start), each point with `noise_m` of noise, written as
/// robofish's track CSV to `csv`. Returns the true offset of the clocks (`t_run = offset +
/// t_video` puts each frame at the moment the fish was where it shows it): a camera's delay is
/// part of it, as the video's clock alone cannot tell the two apart.
pub fn film(
    swim: &IndependentSwim,
    csv: &Path,
    lead_frames: usize,
    noise_m: f64,
    seed: u64,
) -> f64 {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let mut text = track_csv_header();
    let first = swim.frames[0];
    let frames = std::iter::repeat_n(first, lead_frames).chain(swim.frames.iter().copied());
    // Frame k of the video is at k / FPS on its clock and shows the fish of run time
    // first.0 + (k - lead) / FPS (at rest before the run).
    let offset_s = first.0 - lead_frames as f64 / FPS;
    for (k, (_, points)) in frames.enumerate() {
        text.push_str(&format!("{k},{:.6}", k as f64 / FPS));
        for p in points {
            let x = p.x + noise_m * normal(&mut rng);
            let y = p.y + noise_m * normal(&mut rng);
            text.push_str(&format!(",{x:.6},{y:.6}"));
        }
        text.push('\n');
    }
    std::fs::write(csv, text).unwrap();
    offset_s
}
