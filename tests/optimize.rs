//! `robofish optimize` on small budgets: it beats a coarse grid of the same box at about the same
//! cost, never returns a gait beyond the servo's limits (checked by swimming each winner again
//! here), is deterministic for a seed, says so clearly when nothing is feasible, and writes files
//! that robofish itself and Rerun's reader take.

mod common;

use common::{output_text, robofish_in, temp_dir, toml_with};
use robofish::config::FishFile;
use robofish::config::profile::Profile;
use robofish::optimize::evaluate::{DIMENSIONS, evaluate};
use robofish::optimize::{
    Constraints, Evaluated, Goal, Objective, OptimizeError, OptimizeSpec, SearchSpace, optimize,
};
use robofish::recording::reader::RecordingData;

fn spec(objective: Objective, budget: usize, seed: u64) -> OptimizeSpec {
    let file = FishFile::prototype();
    OptimizeSpec {
        space: SearchSpace::from_limits(&file.limits),
        fish: file.fish,
        objective,
        constraints: Constraints::Servo,
        budget,
        seed,
        live_dt_s: file.dt_s,
    }
}

/// `n` points an axis over the search box, swum at the batch step.
fn coarse_grid(spec: &OptimizeSpec, n: usize) -> Vec<Evaluated> {
    use rayon::prelude::*;
    let axis = |i: usize, k: usize| {
        spec.space.lower[i]
            + (spec.space.upper[i] - spec.space.lower[i]) * k as f64 / (n - 1) as f64
    };
    let mut points = vec![];
    for a in 0..n {
        for b in 0..n {
            for c in 0..n {
                for d in 0..n {
                    points.push([axis(0, a), axis(1, b), axis(2, c), axis(3, d)]);
                }
            }
        }
    }
    assert_eq!(points[0].len(), DIMENSIONS);
    points
        .par_iter()
        .map(|x| evaluate(&spec.fish, spec.space.settings(x), None))
        .collect()
}

/// The winner swum again here, at the live step, must keep to the servo's limits.
fn assert_within_the_servo(spec: &OptimizeSpec, e: &Evaluated) {
    let again = evaluate(&spec.fish, e.settings, Some(1e-3));
    let f = again.figures.expect("the winner swims");
    assert!(
        f.command_rate_ratio <= 1.0,
        "winner beyond the servo: {again:?}"
    );
    for (i, x) in SearchSpace::point(&e.settings).iter().enumerate() {
        assert!(
            (spec.space.lower[i]..=spec.space.upper[i]).contains(x),
            "parameter {i} = {x} outside the operator's box"
        );
    }
}

#[test]
fn the_fastest_gait_on_a_small_budget_beats_a_coarse_grid_and_keeps_to_the_servo() {
    // 3^4 = 81 grid points against 200 candidates. The fastest gait sits on the grid's own
    // corners (the operator's largest amplitude at a long wave, where the motors' torque binds),
    // so the grid's best is a hard mark to pass.
    let s = spec(Objective::Speed, 200, 7);
    let grid = coarse_grid(&s, 3);
    let grid_best = grid
        .iter()
        .filter(|e| e.feasible(Constraints::Servo))
        .map(|e| e.figures.unwrap().speed_m_s)
        .fold(0.0, f64::max);
    let outcome = optimize(&s, &|| {}).unwrap();
    let w = &outcome.winners[0];
    let u = w.evaluated.figures.unwrap().speed_m_s;
    println!("optimiser {u:.4} m/s against the coarse grid's {grid_best:.4} m/s");
    assert!(u > grid_best, "optimiser {u} against grid {grid_best}");
    assert_within_the_servo(&s, &w.evaluated);
    assert!(outcome.archive.len() <= 200);
}

#[test]
fn the_cheapest_gait_at_a_speed_beats_a_coarse_grid_and_swims_that_fast() {
    let speed_m_s = 0.3;
    let s = spec(Objective::Cot { speed_m_s }, 100, 3);
    let grid = coarse_grid(&s, 3);
    let grid_best = grid
        .iter()
        .filter(|e| e.feasible(Constraints::Servo))
        .filter_map(|e| e.figures)
        .filter(|f| f.speed_m_s >= speed_m_s)
        .map(|f| f.cost_of_transport_j_m)
        .fold(f64::INFINITY, f64::min);
    let outcome = optimize(&s, &|| {}).unwrap();
    let w = &outcome.winners[0];
    let f = w.evaluated.figures.unwrap();
    println!(
        "optimiser {:.4} J/m at {:.3} m/s against the coarse grid's {grid_best:.4} J/m",
        f.cost_of_transport_j_m, f.speed_m_s
    );
    assert!(f.speed_m_s >= speed_m_s);
    assert!(f.cost_of_transport_j_m < grid_best);
    assert_within_the_servo(&s, &w.evaluated);
    assert_eq!(w.goal, Goal::Cheapest { speed_m_s });
}

#[test]
fn the_front_runs_from_cheap_to_fast_and_every_winner_keeps_to_the_servo() {
    let s = spec(Objective::SpeedAtCot, 150, 11);
    let outcome = optimize(&s, &|| {}).unwrap();
    assert_eq!(outcome.winners.len(), 5);
    for w in &outcome.winners {
        assert_within_the_servo(&s, &w.evaluated);
    }
    // Along the front, faster always costs more: no point of it is dominated.
    for pair in outcome.front.windows(2) {
        let (a, b) = (pair[0].figures.unwrap(), pair[1].figures.unwrap());
        assert!(a.speed_m_s < b.speed_m_s && a.cost_of_transport_j_m <= b.cost_of_transport_j_m);
    }
    for e in outcome
        .archive
        .iter()
        .map(|(_, e)| e)
        .filter(|e| e.feasible(s.constraints))
    {
        let f = e.figures.unwrap();
        let dominated_or_on = outcome.front.iter().any(|p| {
            let g = p.figures.unwrap();
            g.speed_m_s >= f.speed_m_s && g.cost_of_transport_j_m <= f.cost_of_transport_j_m
        });
        assert!(
            dominated_or_on,
            "{e:?} is neither on the front nor behind it"
        );
    }
}

#[test]
fn a_fish_whose_motors_are_too_weak_swims_slowly_and_the_torque_is_named() {
    // A motor of 1 mN m: the torque-limited servo swims what it can, which is next to nothing.
    let file = FishFile::prototype();
    let text = toml_with(&file.text, "servo", "stall_torque_n_m", "0.001");
    let weak = FishFile::parse(std::path::Path::new("weak.toml"), &text).unwrap();
    let s = OptimizeSpec {
        fish: weak.fish,
        ..spec(Objective::Speed, 40, 1)
    };
    let outcome = optimize(&s, &|| {}).unwrap();
    let w = &outcome.winners[0];
    let f = w.evaluated.figures.unwrap();
    assert!(
        f.speed_m_s < 0.05,
        "a 1 mN m motor swims at {} m/s",
        f.speed_m_s
    );
    assert!(f.torque_limited_share > 0.9, "{f:?}");
    assert!(
        w.binding
            .contains(&robofish::optimize::Binding::StallTorque),
        "{:?}",
        w.binding
    );
}

#[test]
fn a_search_box_with_nothing_the_servo_can_follow_is_told_so() {
    // Only gaits that command the joints faster than the servo's top speed.
    let s = OptimizeSpec {
        space: SearchSpace {
            lower: [2.9, 0.12, 0.3, 8.0],
            upper: [3.0, 0.135, 0.32, 10.0],
        },
        ..spec(Objective::Speed, 40, 1)
    };
    match optimize(&s, &|| {}) {
        Err(e @ OptimizeError::NothingFeasible { .. }) => {
            let text = e.to_string();
            assert!(text.contains("nothing feasible"), "{text}");
            assert!(text.contains("top speed"), "{text}");
            assert!(text.contains("--constraints none"), "{text}");
        }
        other => panic!("expected nothing feasible, got {other:?}"),
    }
}

#[test]
fn the_command_writes_what_robofish_and_rerun_read_and_repeats_itself_for_a_seed() {
    let dir = temp_dir("optimize-cli");
    let run = |out: &str| {
        robofish_in(
            &dir,
            &["optimize", "--budget", "60", "--seed", "5", "--out", out],
        )
    };
    let o = run("a");
    assert!(o.status.success(), "{}", output_text(&o));
    let text = output_text(&o);
    assert!(
        text.contains("fastest") && text.contains("binding:"),
        "{text}"
    );
    assert!(text.contains("best of the study's grid"), "{text}");
    let o = run("b");
    assert!(o.status.success(), "{}", output_text(&o));
    let csv = |d: &str| std::fs::read_to_string(dir.join(d).join("points.csv")).unwrap();
    assert_eq!(
        csv("a"),
        csv("b"),
        "the same seed gives the same candidates"
    );
    let rows = csv("a").lines().count() - 1;
    assert!((30..=60).contains(&rows), "{rows} candidates");

    // The fish file with the winner as a preset, and the profile that plays it, both load.
    let out = dir.join("a");
    let fish = FishFile::load(&out.join("fish-optimized.toml")).unwrap();
    let preset = fish
        .presets
        .iter()
        .find(|p| p.name == "opt fastest")
        .expect("the winner's preset");
    let profile = Profile::load(&out.join("optimized.toml"), &fish.fish, &fish.limits).unwrap();
    let first = profile.settings_at(0.0, &robofish::model::SwimSettings::defaults(&fish.fish));
    assert_eq!(first.frequency_hz, preset.gait.frequency_hz);
    // The shipped presets are kept beside it.
    assert!(fish.presets.iter().any(|p| p.name == "cruise"));

    // Rerun's reader takes the recording: the candidates, the front, the winners and the report.
    let rec = RecordingData::read(&out.join("optimize.rrd")).unwrap();
    let entities = rec.entities();
    for e in [
        "/optimize/feasible",
        "/optimize/front",
        "/optimize/winners",
        "/optimize/grid_best",
    ] {
        assert!(entities.contains(e), "{e} missing from {entities:?}");
    }
    assert!(rec.text_document("/report").unwrap().contains("fastest"));

    // Running again into a folder with an older run replaces its presets, not the operator's.
    let again = robofish_in(
        &dir,
        &[
            "optimize",
            "--budget",
            "40",
            "--fish",
            "a/fish-optimized.toml",
            "--out",
            "c",
        ],
    );
    assert!(again.status.success(), "{}", output_text(&again));
    let fish = FishFile::load(&dir.join("c/fish-optimized.toml")).unwrap();
    assert_eq!(
        fish.presets
            .iter()
            .filter(|p| p.name.starts_with("opt "))
            .count(),
        1
    );
}

#[test]
fn bad_flags_are_refused_with_what_is_allowed() {
    let dir = temp_dir("optimize-flags");
    for (args, says) in [
        (vec!["--objective", "cot"], "needs --speed"),
        (vec!["--objective", "cot", "--speed", "-1"], "above 0"),
        (vec!["--objective", "cot", "--speed", "nan"], "above 0"),
        (vec!["--speed", "0.3"], "--speed is for --objective cot"),
        (vec!["--budget", "0"], "from 20 to 200000"),
        (vec!["--objective", "fastest"], "possible values"),
        (vec!["--constraints", "loose"], "possible values"),
        (vec!["--fish", "/dev/null"], "/dev/null"),
    ] {
        let mut all = vec!["optimize"];
        all.extend(&args);
        let o = robofish_in(&dir, &all);
        let text = output_text(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {text}");
        assert!(text.contains(says), "{args:?}: {text}");
        assert!(!text.contains("panicked"), "{args:?}: {text}");
    }
    assert!(
        std::fs::read_dir(&dir).unwrap().next().is_none(),
        "nothing written"
    );
}

#[test]
fn the_batch_and_the_live_step_judge_the_servo_rate_alike() {
    // The commanded rate read off samples 2 pi f dt apart was lower at the batch step than at
    // the live one, and a gait on the servo's edge failed the re-check by that hair.
    let fish = FishFile::prototype().fish;
    for (f, a, l) in [
        (1.0, 0.1, 1.0),
        (1.5, 0.2, 1.5),
        (2.0, 0.15, 1.2),
        (2.5, 0.1, 2.0),
    ] {
        let settings = robofish::model::SwimSettings {
            frequency_hz: f,
            tail_amplitude_bl: a,
            wavelength_m: l,
            ..robofish::model::SwimSettings::defaults(&fish)
        };
        let ratio = |dt: Option<f64>| {
            evaluate(&fish, settings, dt)
                .figures
                .expect("swims")
                .command_rate_ratio
        };
        let (batch, live) = (ratio(None), ratio(Some(1e-3)));
        assert!(
            (batch - live).abs() <= 1e-9 * live,
            "{f} Hz {a} BL {l} m: {batch} at the batch step, {live} at the live one"
        );
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig { cases: 6, .. proptest::prelude::ProptestConfig::default() })]

    /// Issue: a fish whose fastest gait sits on the servo's rate limit returned no winner (every
    /// candidate failed the live-step re-check by a hair). For random fish files the validator
    /// accepts, a small search returns a winner that passes the re-check, or says why nothing can
    /// swim.
    #[test]
    fn optimize_returns_a_winner_that_passes_the_live_step_or_says_why_none_can(
        speed in 0.4f64..1.5,
        lag in 0.5f64..3.0,
        normal in 0.4f64..2.5,
        tangential in 0.4f64..2.5,
        added in 0.4f64..2.5,
        lighthill in 0.4f64..2.5,
        seed in 0u64..1000,
    ) {
        let p = FishFile::prototype();
        let mut text = p.text.clone();
        for (table, key, scale, base) in [
            ("servo", "max_rate_rad_s", speed, p.fish.servo.max_rate_rad_s),
            ("servo", "time_constant_s", lag, p.fish.servo.time_constant_s),
            ("water", "normal_drag_coefficient", normal, p.fish.fluid.normal_drag),
            ("water", "tangential_drag_coefficient", tangential, p.fish.fluid.tangential_drag),
            ("water", "added_mass_scale", added, 1.0),
            ("water", "lighthill_force_scale", lighthill, 1.0),
        ] {
            text = toml_with(&text, table, key, &format!("{}", base * scale));
        }
        let Ok(file) = FishFile::parse(std::path::Path::new("drawn.toml"), &text) else {
            // Not a file robofish loads (the step rules): not a case.
            return Ok(());
        };
        let s = OptimizeSpec {
            space: SearchSpace::from_limits(&file.limits),
            fish: file.fish.clone(),
            objective: Objective::Speed,
            constraints: Constraints::Servo,
            budget: 60,
            seed,
            live_dt_s: file.dt_s,
        };
        match optimize(&s, &|| {}) {
            Ok(outcome) => {
                let w = &outcome.winners[0];
                let again = evaluate(&s.fish, w.evaluated.settings, Some(s.live_dt_s));
                proptest::prop_assert!(
                    robofish::optimize::search::acceptable(Goal::Fastest, &again, s.constraints),
                    "the winner fails the live step: {again:?}"
                );
            }
            Err(e @ OptimizeError::NothingFeasible { .. }) => {
                proptest::prop_assert!(e.to_string().contains("nothing feasible"));
            }
            Err(e) => proptest::prop_assert!(false, "no winner and no reason: {e}"),
        }
    }
}
