//! The model against an independent implementation of docs/model.md in NumPy
//! (`benches/reference/fish_model.py`, written from the page, not from this code): the speed of
//! the defaults from rest at the same step agrees. `.ci/test-deps` installs NumPy.

mod common;

#[test]
fn an_independent_numpy_implementation_swims_at_the_same_speed() {
    let root = env!("CARGO_MANIFEST_DIR");
    let o = std::process::Command::new("python3")
        .arg(format!("{root}/benches/reference/fish_model.py"))
        .args(["--duration", "40", "--dt", "0.01", "--json"])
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
            "40",
            "--dt",
            "0.01",
            "--json",
        ],
    );
    assert!(o.status.success(), "{}", common::output_text(&o));
    let ours: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let (u_numpy, u_ours) = (
        numpy["speed_m_s"].as_f64().unwrap(),
        ours["swim"]["speed_m_s"].as_f64().unwrap(),
    );
    let relative = (u_ours - u_numpy).abs() / u_numpy;
    eprintln!("U: robofish {u_ours:.9} m/s, NumPy {u_numpy:.9} m/s, relative {relative:.1e}");
    // The two take the command's derivatives by different routes (jets and tables here,
    // central differences there): agreement to a millionth is the same equations solved.
    assert!(
        relative < 1e-6,
        "robofish {u_ours} m/s, NumPy {u_numpy} m/s"
    );
}
