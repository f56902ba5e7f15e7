//! The `robofish` binary as a user runs it.

mod common;
use common::{robofish, stderr};

#[test]
fn headless_json_report_is_a_plausible_swimmer() {
    let dir = std::env::temp_dir().join(format!("robofish-cli-{}", std::process::id()));
    let rrd = dir.join("run.rrd");
    let o = robofish(&[
        "sim",
        "--headless",
        "--duration",
        "40",
        "--json",
        "--record",
        rrd.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    let speed_bl = v["swim"]["speed_bl_s"].as_f64().unwrap();
    let st = v["swim"]["strouhal"].as_f64().unwrap();
    assert!((0.1..1.5).contains(&speed_bl), "speed {speed_bl} BL/s");
    assert!((0.15..0.8).contains(&st), "Strouhal {st}");
    assert!(v["gaits"]["performance_index"].as_f64().is_some());
    assert!(
        v["gaits"]["lighthill_cost_of_transport_j_m"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    assert!(
        v["gaits"]["sinusoid_cost_of_transport_j_m"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    assert_eq!(v["recording"].as_str().unwrap(), rrd.to_str().unwrap());
    assert!(std::fs::metadata(&rrd).unwrap().len() > 10_000);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn the_table_report_reads_like_one() {
    let o = robofish(&[
        "sim",
        "--headless",
        "--duration",
        "35",
        "--no-record",
        "--tbf",
        "1.2",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    for needle in [
        "swimming speed U",
        "Strouhal number",
        "performance index",
        "TBF 1.200 Hz",
    ] {
        assert!(out.contains(needle), "no '{needle}' in\n{out}");
    }
}

#[test]
fn invalid_flags_exit_with_2_and_say_what_is_allowed() {
    let cases: &[(&[&str], &str)] = &[
        (
            &["--tbf", "-1"],
            "--tbf -1: the tail-beat frequency must be from 0.05 to 3 Hz",
        ),
        (
            &["--amplitude", "0.2", "--wavelength", "0.3"],
            "--amplitude: the chord fit cannot follow",
        ),
        (
            &["--gait", "crawl"],
            "invalid value 'crawl' for '--gait <GAIT>'",
        ),
        (
            &["--wavelength", "0"],
            "--wavelength 0: the wavelength must be from 0.3 to 5 m",
        ),
        (&["--dt", "0.5"], "--dt 0.5: the integration step must be"),
        (&["--goal", "3"], "'3' is not a point"),
        (
            &["--duration", "nan"],
            "--duration NaN: must be more than 0",
        ),
        (
            &["--fish", "/nonexistent.toml"],
            "/nonexistent.toml: cannot read the file",
        ),
    ];
    for (flags, message) in cases {
        let mut args = vec!["sim", "--headless", "--no-record"];
        args.extend_from_slice(flags);
        let o = robofish(&args);
        assert_eq!(o.status.code(), Some(2), "{flags:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(message), "{flags:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"), "{flags:?}");
    }
}
