//! Whatever the validators accept, the report is numbers: no fish file and no profile that
//! loads makes `sim` or `play` print NaN or infinity.

use proptest::prelude::*;
use robofish::cli::report_table;
use robofish::config::FishFile;
use robofish::config::profile::Profile;
use robofish::sim::{RunSpec, SwimSettings, simulate};
use std::path::Path;

mod common;

const PROTOTYPE: &str = include_str!("../profiles/fish-74cm.toml");

/// `text` with `table.key` set to `value`.
fn set(text: &str, table: &str, key: &str, value: f64) -> String {
    common::toml_with(text, table, key, &format!("{value:?}"))
}

/// Log-uniform between `lo` and `hi`, and sometimes exactly an end: the validators' edges.
fn spread(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        1 => Just(lo),
        1 => Just(hi),
        6 => (0.0..1.0f64).prop_map(move |u| lo * (hi / lo).powf(u)),
    ]
}

/// Printed anywhere in a report, these mean something went wrong.
fn has_non_number(text: &str) -> bool {
    text.split(|c: char| !c.is_ascii_alphanumeric() && c != '_')
        .any(|w| matches!(w, "NaN" | "inf" | "Infinity"))
}

fn fish_text() -> impl Strategy<Value = String> {
    (
        (spread(0.02, 3.0), spread(0.02, 3.0), spread(0.02, 3.0)),
        (
            spread(0.01, 200.0),
            spread(0.01, 200.0),
            spread(0.01, 200.0),
        ),
        (spread(0.005, 1.5), spread(0.005, 1.5), spread(0.005, 1.5)),
        (
            spread(1.0, 2000.0),
            spread(0.001, 10.0),
            spread(0.001, 10.0),
        ),
        (
            spread(0.002, 1.0),
            spread(0.1, 100.0),
            (0.0..1.0f64).prop_map(|u| 0.01 * 120f64.powf(u)),
        ),
        (0.0..1.0f64, 0.0..1.0f64, spread(0.05, 3.0)),
    )
        .prop_map(|(lengths, masses, depths, water, servo, gait)| {
            let mut t = PROTOTYPE.to_string();
            for (i, name) in ["head", "body", "tail"].into_iter().enumerate() {
                let pick = |v: (f64, f64, f64)| [v.0, v.1, v.2][i];
                t = set(&t, name, "length_m", pick(lengths));
                t = set(&t, name, "mass_kg", pick(masses));
                t = set(&t, name, "depth_m", pick(depths));
            }
            t = set(&t, "water", "density_kg_m3", water.0);
            t = set(&t, "water", "tangential_drag_coefficient", water.1);
            t = set(&t, "water", "normal_drag_coefficient", water.2);
            t = set(&t, "servo", "time_constant_s", servo.0);
            t = set(&t, "servo", "max_rate_rad_s", servo.1);
            // The stall torque as a share of the strongest motor the step follows on this fish
            // (model::time_scales::motor_time_scale_s), a little past it at times: drawn from the whole
            // physical range, almost every motor is too strong for some light link.
            let lightest_inertia = (0..3)
                .map(|i| {
                    let (l, m, d) = (
                        [lengths.0, lengths.1, lengths.2][i],
                        [masses.0, masses.1, masses.2][i],
                        [depths.0, depths.1, depths.2][i],
                    );
                    (m + 0.25 * std::f64::consts::PI * water.0 * d * d * l) * l * l / 12.0
                })
                .fold(f64::INFINITY, f64::min);
            let strongest = 0.5 * lightest_inertia * servo.1 / (10.0 * 0.001);
            t = set(
                &t,
                "servo",
                "stall_torque_n_m",
                (servo.2 * strongest).clamp(0.001, 1000.0),
            );
            // Amplitude and wavelength as fractions of what the limits allow.
            t = set(&t, "gait", "tail_amplitude_bl", 0.25 * gait.0);
            t = set(&t, "gait", "wavelength_m", 0.3 + 4.7 * gait.1);
            t = set(&t, "gait", "frequency_hz", gait.2);
            t
        })
}

/// The property over random fish files; returns whether the file was accepted.
fn accepted_fish_reports_numbers(text: &str) -> Result<bool, TestCaseError> {
    let Ok(file) = FishFile::parse(Path::new("random.toml"), text) else {
        // Refused with a message: fine (the message tests are elsewhere).
        return Ok(false);
    };
    let mut spec = RunSpec::new(file.fish.clone());
    spec.dt_s = file.dt_s;
    spec.duration_s = 1.0;
    let report = match simulate(&spec, &mut |_| {}) {
        Ok(r) => r,
        Err(e) => return Err(TestCaseError::fail(format!("accepted, then {e}\n{text}"))),
    };
    let table = report_table::render(&report, None);
    prop_assert!(!has_non_number(&table), "{table}\n{text}");
    let debug = format!("{report:?}");
    prop_assert!(!has_non_number(&debug), "{debug}\n{text}");
    Ok(true)
}

#[test]
fn an_accepted_fish_file_gives_a_report_of_numbers() {
    // ROBOFISH_FISH_CASES=500 for a longer search.
    let cases = std::env::var("ROBOFISH_FISH_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(32);
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig {
        cases,
        ..ProptestConfig::default()
    });
    let accepted = std::sync::atomic::AtomicU32::new(0);
    let result = runner.run(&fish_text(), |text| {
        if accepted_fish_reports_numbers(&text)? {
            accepted.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    let accepted = accepted.into_inner();
    eprintln!("{accepted} of {cases} random fish files accepted and swum");
    // The property says nothing if the validator refused almost everything (about 40 % are
    // accepted: a floor of an eighth fails by chance about once in ten thousand runs).
    assert!(accepted >= cases / 8, "only {accepted} of {cases} accepted");
}

fn profile_text() -> impl Strategy<Value = String> {
    let keyframe = (
        0.0..20.0f64,
        proptest::option::of(0.0..=3.0f64),
        proptest::option::of(0.0..=0.25f64),
        proptest::option::of(0.3..=5.0f64),
        proptest::option::of(-20.0..=20.0f64),
        proptest::option::of(prop_oneof![Just("lighthill"), Just("sinusoid")]),
    );
    (
        prop::collection::vec(keyframe, 1..8),
        prop_oneof![Just("hold"), Just("linear")],
    )
        .prop_map(|(mut frames, interpolation)| {
            frames.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut t = format!("name = \"random\"\ninterpolation = \"{interpolation}\"\n");
            for (time, f, a, l, s, g) in frames {
                t.push_str(&format!("\n[[keyframe]]\ntime_s = {time:?}\n"));
                let mut line = |k: &str, v: Option<f64>| {
                    if let Some(v) = v {
                        t.push_str(&format!("{k} = {v:?}\n"));
                    }
                };
                line("frequency_hz", f);
                line("tail_amplitude_bl", a);
                line("wavelength_m", l);
                line("steering_deg", s);
                if let Some(g) = g {
                    t.push_str(&format!("gait = \"{g}\"\n"));
                }
            }
            t
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    #[test]
    fn an_accepted_profile_plays_to_a_report_of_numbers(text in profile_text()) {
        let file = FishFile::prototype();
        let Ok(profile) = Profile::parse(Path::new("random.toml"), &text, &file.fish, &file.limits) else {
            return Ok(());
        };
        let dir = std::env::temp_dir().join(format!("robofish-numbers-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("random.toml");
        std::fs::write(&path, &text).unwrap();
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_robofish"))
            .args(["play", path.to_str().unwrap(), "--headless", "--no-record"])
            .output()
            .unwrap();
        let out = String::from_utf8_lossy(&o.stdout).into_owned();
        prop_assert!(o.status.success(), "{}\n{text}", String::from_utf8_lossy(&o.stderr));
        prop_assert!(!has_non_number(&out), "{out}\n{text}");
        // The schedule is numbers at every time too.
        let base = SwimSettings::defaults(&file.fish);
        for i in 0..=40 {
            let s = profile.settings_at(i as f64 * 0.5, &base);
            prop_assert!(!has_non_number(&format!("{s:?}")), "{s:?}");
        }
    }
}
