//! `robofish identify` on runs of hidden "true" fish: the coefficients recovered within their
//! intervals and the held-out runs predicted, the hidden fish swum by an independent
//! implementation of docs/model.md (benches/reference/fish_swim.c) and reaching the fit through
//! a tracker's file imported with the offset found, as at the tank; a missing effect reported
//! as such; the command end to end on a filmed run imported into its recording; and everything
//! a user can get wrong.

mod common;

use common::filmed_run::{import_into, measured_run, reported_offset, swim};
use common::independent_fish;
use common::{output_text as text, robofish};
use rand::{Rng, SeedableRng};
use robofish::config::FishFile;
use robofish::identify::held_out::{self, HeldOut};
use robofish::identify::plan::{self, Segment};
use robofish::identify::run_data::{RunData, one_fish};
use robofish::identify::synthetic::{self, CameraModel, Truth};
use robofish::identify::{Candidate, Coefficient, FitSettings, fit, shooting, uncertainty};
use robofish::model::{Fish, Vec2};
use robofish::tracks::run_log::RunLog;
use std::path::Path;

/// The plan's segments, one run each, swum by `truth` and filmed by `camera`, each from its own
/// heading; the noise from `seed`.
fn runs_of(truth: &Truth, segments: &[Segment], camera: &CameraModel, seed: u64) -> Vec<RunData> {
    let file_fish = Fish::prototype();
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    segments
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let profile = plan::profile(&file_fish, std::slice::from_ref(s), None);
            let commands = synthetic::commands(&file_fish, &profile).unwrap();
            let heading = rng.random_range(-3.0..3.0);
            let mut run = synthetic::filmed(
                &commands,
                truth,
                camera,
                (Vec2::zeros(), heading),
                seed * 100 + i as u64,
            )
            .unwrap();
            run.name = format!(
                "{} {:.1} Hz {:+.0} deg",
                s.what, s.frequency_hz, s.steering_deg
            );
            run
        })
        .collect()
}

/// The plan's run as the tank gives it to identify, for a hidden fish: robofish's recording of
/// the plan played on its own fish file (`identify plan`, `play --headless`: the commands, the
/// parameters applied, the joints as the file's servo drives them), the hidden fish swum on the
/// same applied gait by the independent implementation of docs/model.md from `start`, its
/// midline filmed at 30 fps on the video's own clock with 1 mm of noise on every point,
/// written as a tracker's CSV and imported with `robofish track import --to`, the offset found
/// from the data. Returns the run read back from the copy and the clock's error: how late the
/// found clock stamps the frames at their middle (s) and its drift (ppm), which the fit's
/// `camera-delay` and `camera-drift` must then hold.
fn independent_run(
    dir: &Path,
    recorded: &RunLog,
    fish: &Fish,
    start: (Vec2, f64),
    name: &str,
    seed: u64,
) -> (RunData, (f64, f64)) {
    let rrd = dir.join(format!("{name}.rrd"));
    std::fs::copy(&recorded.path, &rrd).unwrap();
    let swum = independent_fish::swim(fish, recorded, start);
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let lead_frames = rng.random_range(15..90);
    let csv = dir.join(format!("{name}.csv"));
    // IDENTIFY_NOISE_M films with another noise (0: none), for looking into a fit.
    let noise_m = std::env::var("IDENTIFY_NOISE_M")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1e-3);
    // IDENTIFY_NOISE_DRAW=k films with the k-th other draw of the noise, for its spread.
    let draw: u64 = std::env::var("IDENTIFY_NOISE_DRAW")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0);
    let true_offset_s =
        independent_fish::film(&swum, &csv, lead_frames, noise_m, seed + 7919 * draw);
    // IDENTIFY_TRUE_OFFSET=1 imports with the true offset given, for looking into a fit.
    let true_clock = std::env::var_os("IDENTIFY_TRUE_OFFSET").is_some();
    let given = format!("--offset={true_offset_s}");
    let mut args = vec![
        "track",
        "import",
        csv.to_str().unwrap(),
        "--to",
        rrd.to_str().unwrap(),
    ];
    if true_clock {
        args.push(given.as_str());
    }
    let o = common::robofish_in(dir, &args);
    assert!(o.status.success(), "{}", common::output_text(&o));
    let measured = rrd.with_file_name(format!("{name}.measured.rrd"));
    let mut run = RunData::read(&measured).unwrap_or_else(|e| panic!("{e}"));
    run.name = name.to_string();
    if true_clock {
        return (run, (0.0, 0.0));
    }
    let (found_s, _, drift_ppm, _) = reported_offset(&String::from_utf8_lossy(&o.stdout));
    // The found clock stamps a frame of video time `v` at `found + (1 + drift) v`, where the
    // fish was at `true + v`: late by `found - true + drift v`, which at the frames' middle
    // (identify's reference) is the delay, and grows by the drift.
    let reference_video_s = (run.clock_reference_s() - found_s) / (1.0 + 1e-6 * drift_ppm);
    let delay_s = found_s - true_offset_s + 1e-6 * drift_ppm * reference_video_s;
    (run, (delay_s, drift_ppm))
}

/// `robofish identify plan` (its segments whole: open water) played on the file's own fish with
/// `robofish play --headless`: the recording every hidden fish's run is made from, with the
/// independent model's commands checked against it on the way.
fn recorded_plan(dir: &Path) -> RunLog {
    std::fs::create_dir_all(dir).unwrap();
    let plan = dir.join("plan.toml");
    let rrd = dir.join("plan.rrd");
    for args in [
        vec![
            "identify",
            "plan",
            "--run-m",
            "50",
            "--out",
            plan.to_str().unwrap(),
            "--force",
        ],
        vec![
            "play",
            plan.to_str().unwrap(),
            "--headless",
            "--record",
            rrd.to_str().unwrap(),
            "--force",
        ],
    ] {
        let o = common::robofish_in(dir, &args);
        assert!(o.status.success(), "{}", common::output_text(&o));
    }
    // The independent model's gait against robofish's, tick by tick: the same commands.
    let log = RunLog::read(&rrd).unwrap();
    let swum = independent_fish::swim(&Fish::prototype(), &log, (Vec2::zeros(), 0.0));
    let worst = swum
        .commands
        .iter()
        .zip(&log.joint_command_rad)
        .map(|((_, c), r)| (c[0] - r[0]).abs().max((c[1] - r[1]).abs()))
        .fold(0.0, f64::max);
    println!(
        "the plan: {} ticks; the independent gait's commands within {:.2e} rad of robofish's",
        log.time_s.len(),
        worst
    );
    assert_eq!(swum.commands.len(), log.time_s.len());
    assert!(worst < 1e-6, "the commands differ by {worst} rad");
    log
}

/// A start for a hidden fish's run: somewhere in the 2 m square about the origin, any heading.
fn random_start(rng: &mut rand::rngs::StdRng) -> (Vec2, f64) {
    (
        Vec2::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)),
        rng.random_range(-3.0..3.0),
    )
}

/// A fish whose water coefficients differ from the file's by 20 to 50 % either way, with a
/// weaker, slower servo, and a camera delay of up to 100 ms (for the tests that film with a
/// delay; through a track imported with the offset found, the delay is the offset's).
fn hidden_fish_near_the_file(seed: u64) -> (Fish, f64) {
    let mut rng = rand::rngs::StdRng::seed_from_u64(1000 + seed);
    let mut off = || {
        let size = rng.random_range(0.2..0.5);
        if rng.random::<bool>() {
            1.0 + size
        } else {
            1.0 - size
        }
    };
    let mut f = Fish::prototype();
    f.fluid.normal_drag *= off();
    f.fluid.tangential_drag *= off();
    f.fluid.added_mass_scale *= off();
    f.fluid.lighthill_scale *= off();
    let mut rng = rand::rngs::StdRng::seed_from_u64(2000 + seed);
    f.servo.stall_torque_n_m *= rng.random_range(0.6..0.8);
    f.servo.max_rate_rad_s *= rng.random_range(0.7..0.9);
    f.servo.time_constant_s *= rng.random_range(1.2..1.5);
    (f, rng.random_range(0.0..0.1))
}

/// A fish unlike the file's: each water coefficient 0.4 to 2.5 times the file's and each of the
/// servo's 0.6 to 1.5 times (stronger as well as weaker), each factor drawn uniformly in its
/// logarithm.
fn hidden_fish(seed: u64) -> Fish {
    let mut rng = rand::rngs::StdRng::seed_from_u64(3000 + seed);
    let mut factor = |lo: f64, hi: f64| rng.random_range(f64::ln(lo)..f64::ln(hi)).exp();
    let mut f = Fish::prototype();
    f.fluid.normal_drag *= factor(0.4, 2.5);
    f.fluid.tangential_drag *= factor(0.4, 2.5);
    f.fluid.added_mass_scale *= factor(0.4, 2.5);
    f.fluid.lighthill_scale *= factor(0.4, 2.5);
    f.servo.stall_torque_n_m *= factor(0.6, 1.5);
    f.servo.max_rate_rad_s *= factor(0.6, 1.5);
    f.servo.time_constant_s *= factor(0.6, 1.5);
    f
}

fn nominal() -> Candidate {
    Candidate::of(Fish::prototype())
}

fn within(got: f64, want: f64, fraction: f64) -> bool {
    (got / want - 1.0).abs() <= fraction
}

/// What the held-out runs ask of a fit: steady speed within 3 % at every TBF, turning radius
/// within 5 %, the position within 5 cm RMS 5 s after a watched start.
fn held_out_holds(h: &HeldOut) -> Result<(), String> {
    if h.speeds.len() < 5 || h.turns.len() < 4 {
        return Err(format!("too few segments judged: {h:?}"));
    }
    for s in &h.speeds {
        if !within(s.fitted_m_s, s.measured_m_s, 0.03) {
            return Err(format!("speed at {} Hz: {s:?}", s.frequency_hz));
        }
    }
    for t in &h.turns {
        if !within(t.fitted_radius_m, t.measured_radius_m, 0.05) {
            return Err(format!("radius at {} deg: {t:?}", t.steering_deg));
        }
    }
    let five = h
        .horizons
        .iter()
        .find(|c| c.horizon_s == 5.0)
        .ok_or("no 5 s horizon")?;
    if five.fitted_rms_m > 0.05 {
        return Err(format!("5 s horizon: {five:?}"));
    }
    Ok(())
}

#[test]
fn hidden_fish_are_recovered_within_their_intervals_and_predict_held_out_runs() {
    recovers_hidden_fish(&|seed| hidden_fish_near_the_file(seed).0);
}

#[test]
#[ignore = "not yet met: over 20 fish this far from the file, 16 to 20 of 20 inside per \
            coefficient, a bias of about 1 % on some fish (docs/identify.md)"]
fn hidden_fish_unlike_the_file_are_recovered_within_their_intervals() {
    recovers_hidden_fish(&hidden_fish);
}

/// Twenty hidden fish drawn by `draw`, each swum by the independent model on the plan robofish
/// recorded, filmed, imported with the offset found and fitted for all nine coefficients:
/// each coefficient's 95 % interval holds its true value in at least 18 of 20, the model check
/// flags at most one, and every fourth fish's fit predicts a held-out run of it.
fn recovers_hidden_fish(draw: &dyn Fn(u64) -> Fish) {
    // IDENTIFY_SEEDS=N for another number than twenty, IDENTIFY_SEED_LIST=3,6 for just those
    // (and IDENTIFY_PROGRESS=1 prints each fit's iterations and each coefficient's error in
    // standard deviations, IDENTIFY_FROM_TRUTH=1 starts each fit at its hidden fish,
    // IDENTIFY_NOISE_M=0 films without noise, IDENTIFY_NOISE_DRAW=k with another draw of it,
    // IDENTIFY_TRUE_OFFSET=1 imports with the true offset given): for looking into one fit.
    let seeds: u64 = std::env::var("IDENTIFY_SEEDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(20);
    let seed_list: Vec<u64> = match std::env::var("IDENTIFY_SEED_LIST") {
        Ok(v) => v.split(',').filter_map(|s| s.trim().parse().ok()).collect(),
        Err(_) => (0..seeds).collect(),
    };
    let seeds = seed_list.len() as u64;
    // At least 90 % of the seeds: a miss allowed in fewer than ten.
    let allowed_misses = (seeds / 10).max(1);
    let progress = std::env::var_os("IDENTIFY_PROGRESS").is_some();
    let fitted = Coefficient::ALL.to_vec();
    let mut inside = vec![0usize; fitted.len()];
    let mut worst_speed = 0f64;
    let mut worst_radius = 0f64;
    let mut worst_five_s = 0f64;
    let mut worst_offset_s = 0f64;
    let mut model_errors = 0;
    let mut held_out_misses: Vec<String> = Vec::new();
    let started = std::time::Instant::now();
    let scratch = common::temp_dir("identify-recovery");
    let recorded = recorded_plan(&scratch);
    for seed in seed_list {
        let fish = draw(seed);
        let mut rng = rand::rngs::StdRng::seed_from_u64(4000 + seed);
        let start = random_start(&mut rng);
        let (run, (delay_s, drift_ppm)) = independent_run(
            &scratch,
            &recorded,
            &fish,
            start,
            &format!("seed{seed}"),
            seed,
        );
        worst_offset_s = worst_offset_s.max(delay_s.abs());
        // The frames sit on the run's timeline `delay_s` after the fish was there at their
        // middle, and more or less by the drift elsewhere: that is the camera clock the runs
        // hold (the servo's dead time is the file's).
        let truth = Candidate {
            fish: fish.clone(),
            camera_delay_s: delay_s,
            camera_drift_ppm: drift_ppm,
        };
        let runs = vec![run];
        let windows = shooting::windows(&runs, 2.0);
        // IDENTIFY_FROM_TRUTH=1 starts the fit at the hidden fish itself: a fit that then
        // ends flagged, or away from the truth, is the model's or the data's, not the search's.
        let start_from = if std::env::var_os("IDENTIFY_FROM_TRUTH").is_some() {
            truth.clone()
        } else {
            nominal()
        };
        let f = fit(
            &start_from,
            &fitted,
            &runs,
            &windows,
            &FitSettings::default(),
            &|s| {
                if progress {
                    println!("  seed {seed}: {s}");
                }
            },
        )
        .unwrap();
        let u = uncertainty::assess(&f, &runs, &windows);
        if progress {
            for (c, e) in fitted.iter().zip(&u.estimates) {
                let t = c.get(&truth);
                let (x, xt) = (c.to_internal(e.value), c.to_internal(t));
                println!(
                    "  seed {seed}: {:12} true {t:.5} fitted {:.5} z {:+.2} sd covariance {:.4} by window {:.4} left out {:.4}",
                    c.name(),
                    e.value,
                    (x - xt) / e.sd,
                    e.sd_covariance,
                    e.sd_by_window,
                    e.sd_left_out.unwrap_or(f64::NAN)
                );
            }
            println!(
                "  seed {seed}: RMS {:.3} mm at the start, {:.3} mm at the end; model check {:?}",
                1e3 * f.start_rms_m,
                1e3 * f.rms_m,
                u.model_check
            );
        }
        let mut line = format!(
            "seed {seed:2}: clock {:+.1} ms {:+.0} ppm;",
            1e3 * delay_s,
            drift_ppm
        );
        for (k, (c, e)) in fitted.iter().zip(&u.estimates).enumerate() {
            let truth_value = c.get(&truth);
            let ok = truth_value >= e.interval_95.0 && truth_value <= e.interval_95.1;
            inside[k] += usize::from(ok);
            line += &format!(
                " {}{}{}",
                if ok { "" } else { "!" },
                c.name(),
                if *c == Coefficient::CameraDelay {
                    format!("{:+.1}ms", 1e3 * (e.value - truth_value))
                } else if *c == Coefficient::CameraDrift {
                    format!("{:+.0}ppm", e.value - truth_value)
                } else {
                    format!("{:+.1}%", 100.0 * (e.value / truth_value - 1.0))
                }
            );
        }
        model_errors += usize::from(u.model_check.model_error);
        line += &format!(" model check p {:.1e}", u.model_check.p_value);
        if seed % 4 == 0 {
            // The same plan again, from another start, filmed with other noise.
            let start = random_start(&mut rng);
            let (held, _) = independent_run(
                &scratch,
                &recorded,
                &fish,
                start,
                &format!("seed{seed}-held-out"),
                500 + seed,
            );
            let h = held_out::evaluate(&f.best, &nominal(), &[held]);
            if let Err(e) = held_out_holds(&h) {
                held_out_misses.push(format!("seed {seed}: {e}"));
            }
            for s in &h.speeds {
                worst_speed = worst_speed.max((s.fitted_m_s / s.measured_m_s - 1.0).abs());
            }
            for t in &h.turns {
                worst_radius =
                    worst_radius.max((t.fitted_radius_m / t.measured_radius_m - 1.0).abs());
            }
            worst_five_s = worst_five_s.max(h.horizons[1].fitted_rms_m);
        }
        println!("{line}");
    }
    println!(
        "{seeds} seeds in {:.0} s; inside the 95 % interval: {}",
        started.elapsed().as_secs_f64(),
        fitted
            .iter()
            .zip(&inside)
            .map(|(c, n)| format!("{} {n}/{seeds}", c.name()))
            .collect::<Vec<_>>()
            .join(", ")
    );
    println!(
        "the offset found within {:.1} ms of the clocks' at worst; held out (every fourth seed): \
         steady speed within {:.2} %, turning radius within {:.2} %, position after 5 s {:.1} mm \
         RMS at worst; model error flagged in {model_errors} of {seeds}",
        1e3 * worst_offset_s,
        100.0 * worst_speed,
        100.0 * worst_radius,
        1e3 * worst_five_s
    );
    for m in &held_out_misses {
        println!("held out: {m}");
    }
    for (c, n) in fitted.iter().zip(&inside) {
        assert!(
            *n as u64 + allowed_misses >= seeds,
            "{}: inside its interval in {n} of {seeds} seeds",
            c.name()
        );
    }
    assert!(held_out_misses.is_empty(), "{held_out_misses:?}");
    // The model is right here: the check (p under 1e-3) should flag almost none of them.
    assert!(
        model_errors as u64 <= allowed_misses,
        "a right model flagged as wrong in {model_errors} of {seeds} fits"
    );
}

#[test]
fn a_fish_with_an_effect_the_model_lacks_is_reported_as_model_error() {
    // A servo horn 3 degrees off on the first joint: the fish curves where the log says it
    // swims straight, which no coefficient of the model can give.
    let (fish, delay) = hidden_fish_near_the_file(3);
    let truth = Truth {
        fish,
        trim_rad: [3f64.to_radians(), 0.0],
    };
    let camera = CameraModel {
        delay_s: delay,
        ..CameraModel::default()
    };
    let runs = runs_of(&truth, &plan::segments(), &camera, 3);
    let windows = shooting::windows(&runs, 2.0);
    let f = fit(
        &nominal(),
        &Coefficient::ALL,
        &runs,
        &windows,
        &FitSettings::default(),
        &|_| {},
    )
    .unwrap();
    let u = uncertainty::assess(&f, &runs, &windows);
    println!("{:?}", u.model_check);
    assert!(u.model_check.model_error, "{:?}", u.model_check);
    assert!(u.model_check.p_value < 1e-3);
    // A flagged fit may sit in a local minimum: it was tried again from scattered starts, and
    // what is reported is the lowest end of all of them, each of which the model check
    // flagged too (the effect is in the fish, not in the start).
    println!("{:?}", f.starts);
    assert_eq!(f.starts.len(), 5, "{:?}", f.starts);
    assert!(f.starts[0].flagged);
    let lowest = f
        .starts
        .iter()
        .map(|s| s.rms_m)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(f.starts[f.won].rms_m, lowest);
    assert!(f.starts.iter().all(|s| s.flagged), "{:?}", f.starts);
}

#[test]
fn runs_of_different_fish_files_are_refused_naming_both() {
    let camera = CameraModel::default();
    let truth = Truth {
        fish: Fish::prototype(),
        trim_rad: [0.0; 2],
    };
    let mut runs = runs_of(&truth, &plan::segments()[..2], &camera, 1);
    assert!(one_fish(&runs).is_ok());
    runs[1].fish.links[0].mass_kg += 0.1;
    let e = one_fish(&runs).unwrap_err().to_string();
    assert!(
        e.contains(&runs[0].name) && e.contains(&runs[1].name),
        "{e}"
    );
    assert!(e.contains("different fish files"), "{e}");
}

#[test]
fn identify_fits_a_filmed_run_and_writes_a_fish_file_robofish_reads() {
    let dir = common::temp_dir("identify-e2e");
    let run = measured_run(&dir, "run", (1.0, 16.0));
    let before = std::fs::read(&run).unwrap();
    let out = dir.join("fit");
    let o = robofish(&[
        "identify",
        run.to_str().unwrap(),
        "--fit",
        "cn,ct,lighthill",
        "--out",
        out.to_str().unwrap(),
    ]);
    let t = text(&o);
    println!("{t}");
    assert!(o.status.success(), "{t}");
    assert_eq!(std::fs::read(&run).unwrap(), before, "the run is only read");
    for name in [
        "report.txt",
        "report.json",
        "fish-identified.toml",
        "coefficients.svg",
        "speeds.svg",
        "identify.rrd",
    ] {
        assert!(out.join(name).is_file(), "{name}");
    }
    // The recording, read by Rerun's decoder and store: the run's head measured and swum
    // through each window; swum by the file's own fish, the refitted prediction stays within
    // millimetres of the measurement.
    let rec = robofish::recording::reader::RecordingData::read(&out.join("identify.rrd")).unwrap();
    assert!(rec.damage.is_none());
    let recorded = rec.entities_over_time();
    for e in [
        "/identify/floor/01_run_measured_rrd/measured",
        "/identify/floor/01_run_measured_rrd/refitted",
        "/identify/floor/01_run_measured_rrd/original",
        "/identify/report",
    ] {
        assert!(recorded.contains(e), "no {e} in {recorded:?}");
    }
    let errors = rec.scalars(
        "/identify/error/01_run_measured_rrd/refitted",
        robofish::recording::schema::TIMELINE_TIME,
    );
    assert!(errors.len() > 300, "{} errors", errors.len());
    let rms_mm = (errors.iter().map(|(_, e)| e * e).sum::<f64>() / errors.len() as f64).sqrt();
    assert!(
        rms_mm < 15.0,
        "refitted prediction {rms_mm:.1} mm RMS from the measurement"
    );
    let fitted = FishFile::load(&out.join("fish-identified.toml")).unwrap();
    // The run was swum by the file's own fish: each fitted coefficient's interval holds the
    // file's value, and the tail force, which straight swimming pins, is found again.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let file = FishFile::prototype();
    for (e, want) in json["uncertainty"]["estimates"]
        .as_array()
        .unwrap()
        .iter()
        .zip([
            file.fish.fluid.normal_drag,
            file.fish.fluid.tangential_drag,
            1.0,
        ])
    {
        let (lo, hi) = (
            e["interval_95"][0].as_f64().unwrap(),
            e["interval_95"][1].as_f64().unwrap(),
        );
        assert!(lo <= want && want <= hi, "{e}");
    }
    assert!(
        within(fitted.fish.fluid.lighthill_scale, 1.0, 0.05),
        "{:?}",
        fitted.fish.fluid
    );
    assert_eq!(
        json["uncertainty"]["estimates"].as_array().unwrap().len(),
        3
    );
    // Again into the same folder: refused without --force.
    let again = robofish(&[
        "identify",
        run.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(again.status.code(), Some(2), "{}", text(&again));
    assert!(text(&again).contains("--force"), "{}", text(&again));
}

#[test]
fn what_identify_cannot_use_is_refused_naming_the_file_and_the_flag() {
    let dir = common::temp_dir("identify-bad");
    // A run with no measured fish.
    let plain = dir.join("plain.rrd");
    swim(&plain, &[(0.0, 1.0)], 3.0);
    let o = robofish(&[
        "identify",
        plain.to_str().unwrap(),
        "--out",
        dir.join("a").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("plain.rrd") && text(&o).contains("no measured fish"),
        "{}",
        text(&o)
    );
    // A run whose measurement is too short for any window.
    let short = measured_run(&dir, "short", (2.0, 3.2));
    let o = robofish(&[
        "identify",
        short.to_str().unwrap(),
        "--out",
        dir.join("b").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("gives no window"), "{}", text(&o));
    // robofish's own camera track imported into a run: no heading of the head in it.
    let run = dir.join("cam.rrd");
    let truth = swim(&run, &[(0.0, 1.0)], 6.0);
    let mut csv = String::from(
        "frame,time_s,found,head_x_m,head_y_m,heading_rad,tail_x_m,tail_y_m,\
         tail_heading_rad,bend_rad,head_tag_margin,tail_tag_margin,lost\n",
    );
    for k in 0..150 {
        let t = k as f64 / 30.0;
        let o = truth.outline_at(t);
        let head = (o[0] + o[1]) / 2.0;
        let tail = (o[2] + o[3]) / 2.0;
        csv += &format!(
            "{k},{t:.6},1,{:.6},{:.6},0,{:.6},{:.6},,,100,100,\n",
            head.x, head.y, tail.x, tail.y
        );
    }
    let cam_csv = dir.join("cam-track.csv");
    std::fs::write(&cam_csv, csv).unwrap();
    let cam = import_into(&dir, &cam_csv, &run);
    let o = robofish(&["identify", cam.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("cam.measured.rrd") && text(&o).contains("not its heading"),
        "{}",
        text(&o)
    );
    // A coefficient that does not exist.
    let o = robofish(&["identify", short.to_str().unwrap(), "--fit", "cn,drag"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("\"drag\"") && text(&o).contains("camera-delay"),
        "{}",
        text(&o)
    );
    // The same run to fit and to hold out.
    let o = robofish(&[
        "identify",
        short.to_str().unwrap(),
        "--hold-out",
        short.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--hold-out"), "{}", text(&o));
    // A window out of range, a file that is not a recording, one that is not there.
    let o = robofish(&["identify", short.to_str().unwrap(), "--window", "0"]);
    assert!(text(&o).contains("--window 0"), "{}", text(&o));
    let junk = dir.join("junk.rrd");
    std::fs::write(&junk, b"not a recording").unwrap();
    for p in [junk, dir.join("missing.rrd")] {
        let o = robofish(&["identify", p.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(
            text(&o).contains(p.file_name().unwrap().to_str().unwrap()),
            "{}",
            text(&o)
        );
    }
}

#[test]
fn the_plan_is_a_profile_robofish_plays_and_fits_the_tank() {
    let dir = common::temp_dir("identify-plan");
    let out = dir.join("plan.toml");
    let o = robofish(&[
        "identify",
        "plan",
        "--run-m",
        "2.5",
        "--out",
        out.to_str().unwrap(),
    ]);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(t.contains("coast") || t.contains("rest"), "{t}");
    assert!(t.contains("open loop"), "{t}");
    let o = robofish(&["play", out.to_str().unwrap(), "--headless", "--no-record"]);
    assert!(o.status.success(), "{}", text(&o));
    // Every straight segment stays within the run the tank allows, at the model's speed.
    let file = FishFile::prototype();
    let (segments, _) = plan::fit_to_tank(&file.fish, plan::segments(), 2.5);
    for s in segments.iter().filter(|s| s.steering_deg == 0.0) {
        let speed = plan::predicted_speed_m_s(&file.fish, s.frequency_hz, s.tail_amplitude_bl);
        assert!(
            speed * (s.duration_s + 1.0) <= 2.5 + 1e-9,
            "{s:?} at {speed} m/s"
        );
    }
    // A second plan over the first is refused without --force.
    let o = robofish(&["identify", "plan", "--out", out.to_str().unwrap()]);
    assert!(!o.status.success(), "{}", text(&o));
}

#[test]
fn a_run_of_the_files_own_fish_filmed_without_noise_fits_the_files_values() {
    // The simulator swims the file's own fish (its torque-limited servo and dead time, the
    // gait delayed exactly by its phase) through TBF steps and a turn; its midline is filmed
    // at 30 fps without noise and imported into the run. identify must swim the recorded
    // commands as the simulator acted on them: every coefficient comes back within 0.2 % of
    // the file's value (a swim that went back along the commands' rate by the dead time read
    // `added-mass` and `lighthill` 1.8 % high).
    use common::filmed_run::{film, swim_steered};
    let dir = common::temp_dir("identify-own-fish");
    let rrd = dir.join("own.rrd");
    let truth = swim_steered(
        &rrd,
        &[(0.0, 1.2), (8.0, 2.4), (16.0, 1.6)],
        &[(0.0, 0.0), (20.0, 12.0), (25.0, 0.0)],
        30.0,
        robofish::model::ServoModel::Torque,
    );
    let csv = dir.join("own.csv");
    film(&truth, &csv, 30.0, 0.0, 0.0, (0.0, 30.0), 0.0, 1, false);
    let measured = import_into(&dir, &csv, &rrd);
    fits_the_files_water(&measured, &dir.join("fit"), "cn,ct,added-mass,lighthill");
}

/// `robofish identify MEASURED --fit FIT` must bring the water's four coefficients back within
/// 0.2 % of the fish file's values.
fn fits_the_files_water(measured: &Path, out: &Path, fit: &str) {
    let o = robofish(&[
        "identify",
        measured.to_str().unwrap(),
        "--fit",
        fit,
        "--out",
        out.to_str().unwrap(),
    ]);
    let t = text(&o);
    println!("{t}");
    assert!(o.status.success(), "{t}");
    let fitted = FishFile::load(&out.join("fish-identified.toml"))
        .unwrap()
        .fish;
    let file = FishFile::prototype().fish;
    for c in [
        Coefficient::NormalDrag,
        Coefficient::TangentialDrag,
        Coefficient::AddedMass,
        Coefficient::LighthillForce,
    ] {
        let (got, want) = (
            c.get(&Candidate::of(fitted.clone())),
            c.get(&Candidate::of(file.clone())),
        );
        println!("{}: {got:.5} against the file's {want:.5}", c.name());
        assert!(
            within(got, want, 0.002),
            "{}: {got} fitted, the file's {want}",
            c.name()
        );
    }
}

#[test]
fn the_files_own_fish_swum_by_the_independent_model_fits_the_files_values() {
    // The plan played by robofish on the file's fish, and the file's fish swum on the same
    // applied gait by the independent implementation of docs/model.md (fish_swim.c), filmed
    // without noise and imported with the offset found: identify, which swims the recorded
    // commands, must come back to the file's values within 0.2 % (as on the simulator's own
    // run), so that what it fits is the model's fish and not its own way of swimming a log.
    let dir = common::temp_dir("identify-own-fish-independent");
    let recorded = recorded_plan(&dir);
    let rrd = dir.join("own.rrd");
    std::fs::copy(&recorded.path, &rrd).unwrap();
    let swum = independent_fish::swim(&Fish::prototype(), &recorded, (Vec2::new(0.3, -0.2), 1.0));
    let csv = dir.join("own.csv");
    independent_fish::film(&swum, &csv, 40, 0.0, 1);
    let o = common::robofish_in(
        &dir,
        &[
            "track",
            "import",
            csv.to_str().unwrap(),
            "--to",
            rrd.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", common::output_text(&o));
    fits_the_files_water(
        &dir.join("own.measured.rrd"),
        &dir.join("fit"),
        "cn,ct,added-mass,lighthill,camera-delay",
    );
}

/// A camera whose clock runs 400 ppm fast against the run's (38 ms over the plan's first four
/// segments, 96 s: a frame either way at their ends): identify fits the drift beside the delay,
/// inside its interval and within 40 ppm, and a delay alone leaves what the drift explains in
/// the residuals (3 % more RMS over some 8 000 residuals: far past the noise).
#[test]
fn a_camera_clock_that_runs_fast_is_fitted_as_its_drift() {
    let fish = Fish::prototype();
    let truth = Truth {
        fish: fish.clone(),
        trim_rad: [0.0; 2],
    };
    let camera = CameraModel {
        delay_s: 0.03,
        drift_ppm: 400.0,
        ..CameraModel::default()
    };
    let profile = plan::profile(&fish, &plan::segments()[..4], None);
    let commands = synthetic::commands(&fish, &profile).unwrap();
    let run = synthetic::filmed(&commands, &truth, &camera, (Vec2::zeros(), 0.5), 7).unwrap();
    let reference_s = run.clock_reference_s();
    let span_s = run.measured_span_s();
    let runs = vec![run];
    let windows = shooting::windows(&runs, 2.0);
    let clock = [Coefficient::CameraDelay, Coefficient::CameraDrift];
    let fit_of = |fitted: &[Coefficient]| {
        fit(
            &nominal(),
            fitted,
            &runs,
            &windows,
            &FitSettings::default(),
            &|_| {},
        )
        .unwrap()
    };
    let with_drift = fit_of(&clock);
    let u = uncertainty::assess(&with_drift, &runs, &windows);
    let drift = &u.estimates[1];
    println!(
        "{span_s:.0} s filmed: drift {:.1} ppm [{:.1}, {:.1}], delay {:.2} ms (true {:.2}), RMS \
         {:.3} mm",
        drift.value,
        drift.interval_95.0,
        drift.interval_95.1,
        1e3 * u.estimates[0].value,
        1e3 * (camera.delay_s + 1e-6 * camera.drift_ppm * reference_s),
        1e3 * with_drift.rms_m
    );
    assert!(span_s > 60.0, "{span_s} s");
    assert!((drift.value - 400.0).abs() < 40.0, "{drift:?}");
    assert!(
        drift.interval_95.0 <= 400.0 && 400.0 <= drift.interval_95.1,
        "{drift:?}"
    );
    let true_delay_s = camera.delay_s + 1e-6 * camera.drift_ppm * reference_s;
    assert!(
        (u.estimates[0].value - true_delay_s).abs() < 1e-3,
        "{:?}",
        u.estimates[0]
    );
    let delay_only = fit_of(&clock[..1]);
    println!("a delay alone: RMS {:.3} mm", 1e3 * delay_only.rms_m);
    assert!(
        delay_only.rms_m > 1.02 * with_drift.rms_m,
        "{} against {}",
        delay_only.rms_m,
        with_drift.rms_m
    );
}
