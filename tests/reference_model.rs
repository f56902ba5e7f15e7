//! The model against an independent implementation of docs/model.md in NumPy
//! (`benches/reference/fish_model.py`, written from the page, not from this code): the speed of
//! the defaults from rest at the same step agrees, with the lag servo and with the
//! torque-limited servo where the HS-5646WP runs out of torque (2 Hz). `.ci/test-deps` installs
//! NumPy.

mod common;

/// `U` from the NumPy model and from `robofish sim --headless`, the same run at the same step.
fn speeds(servo: &str, frequency_hz: &str, duration_s: &str) -> (f64, f64, serde_json::Value) {
    let root = env!("CARGO_MANIFEST_DIR");
    let o = std::process::Command::new("python3")
        .arg(format!("{root}/benches/reference/fish_model.py"))
        .args(["--duration", duration_s, "--dt", "0.01", "--json"])
        .args(["--servo", servo, "--frequency", frequency_hz])
        .output()
        .expect("python3");
    assert!(
        o.status.success(),
        "the NumPy model needs python3 with numpy (.ci/test-deps): {}",
        common::output_text(&o)
    );
    let numpy: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let o = common::robofish_in(
        &std::env::temp_dir(),
        &[
            "sim",
            "--headless",
            "--no-record",
            "--duration",
            duration_s,
            "--dt",
            "0.01",
            "--tbf",
            frequency_hz,
            "--unlimited",
            "--servo",
            servo,
            "--json",
        ],
    );
    assert!(o.status.success(), "{}", common::output_text(&o));
    let ours: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let window = [
        ours["swim"]["window_start_s"].as_f64().unwrap(),
        ours["swim"]["window_end_s"].as_f64().unwrap(),
    ];
    let theirs = [
        numpy["window_s"][0].as_f64().unwrap(),
        numpy["window_s"][1].as_f64().unwrap(),
    ];
    assert!(
        (window[0] - theirs[0]).abs() < 1e-6 && (window[1] - theirs[1]).abs() < 1e-6,
        "the two report different windows: {window:?} and {theirs:?}"
    );
    (
        numpy["speed_m_s"].as_f64().unwrap(),
        ours["swim"]["speed_m_s"].as_f64().unwrap(),
        ours,
    )
}

#[test]
fn an_independent_numpy_implementation_swims_at_the_same_speed() {
    let (u_numpy, u_ours, _) = speeds("lag", "1.0", "40");
    let relative = (u_ours - u_numpy).abs() / u_numpy;
    eprintln!("lag: U robofish {u_ours:.9} m/s, NumPy {u_numpy:.9} m/s, relative {relative:.1e}");
    // The two take the command's derivatives by different routes (jets and tables here,
    // central differences there): agreement to a millionth is the same equations solved.
    assert!(
        relative < 1e-6,
        "robofish {u_ours} m/s, NumPy {u_numpy} m/s"
    );
}

#[test]
fn the_torque_limited_servo_written_again_from_the_page_swims_at_the_same_speed() {
    // 2 Hz: the motor's torque holds a joint at its edge nearly all the time.
    let (u_numpy, u_ours, ours) = speeds("torque", "2.0", "32.5");
    let share = ours["swim"]["torque_limited_share"].as_f64().unwrap();
    assert!(share > 0.9, "the torque limited only {share} of the window");
    let relative = (u_ours - u_numpy).abs() / u_numpy;
    eprintln!(
        "torque: U robofish {u_ours:.9} m/s, NumPy {u_numpy:.9} m/s, relative {relative:.1e}"
    );
    assert!(
        relative < 1e-6,
        "robofish {u_ours} m/s, NumPy {u_numpy} m/s"
    );
}
