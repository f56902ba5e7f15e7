//! The model against an independent implementation of docs/model.md in NumPy
//! (`benches/reference/fish_model.py`, written from the page, not from this code): the speed of
//! the defaults from rest at the same step agrees, with the lag servo and with the
//! torque-limited servo where the HS-5646WP runs out of torque (2 Hz). `.ci/test-deps` installs
//! NumPy.

mod common;

/// `U` from the NumPy model and from `robofish sim --headless`, the same run at the same step.
fn speeds(servo: &str, frequency_hz: &str, duration_s: &str) -> (f64, f64, serde_json::Value) {
    speeds_with(servo, frequency_hz, "0.1", duration_s, None)
}

/// [`speeds`] at tail amplitude `amplitude_bl`, with the servo driver's torque limit
/// `max_torque_n_m` (none where `None`) given to both: to robofish in a fish file.
fn speeds_with(
    servo: &str,
    frequency_hz: &str,
    amplitude_bl: &str,
    duration_s: &str,
    max_torque_n_m: Option<f64>,
) -> (f64, f64, serde_json::Value) {
    let root = env!("CARGO_MANIFEST_DIR");
    let mut numpy = std::process::Command::new("python3");
    numpy
        .arg(format!("{root}/benches/reference/fish_model.py"))
        .args(["--duration", duration_s, "--dt", "0.01", "--json"])
        .args(["--servo", servo, "--frequency", frequency_hz])
        .args(["--amplitude", amplitude_bl]);
    let dir = std::env::temp_dir().join(format!(
        "robofish-reference-{}-{frequency_hz}-{amplitude_bl}-{max_torque_n_m:?}",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    let fish_path = dir.join("fish.toml");
    let mut fish_text = robofish::config::FishFile::prototype().text;
    if let Some(limit) = max_torque_n_m {
        numpy.args(["--max-torque", &limit.to_string()]);
        fish_text = fish_text.replace(
            "stall_torque_n_m = 1.11\n",
            &format!("stall_torque_n_m = 1.11\nmax_torque_n_m = {limit}\n"),
        );
        assert!(
            fish_text.contains("max_torque_n_m = "),
            "the file's text changed"
        );
    }
    std::fs::write(&fish_path, fish_text).unwrap();
    let o = numpy.output().expect("python3");
    assert!(
        o.status.success(),
        "the NumPy model needs python3 with numpy (.ci/test-deps): {}",
        common::output_text(&o)
    );
    let numpy: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let o = common::robofish_in(
        &dir,
        &[
            "sim",
            "--headless",
            "--no-record",
            "--duration",
            duration_s,
            "--dt",
            "0.01",
            "--fish",
            fish_path.to_str().unwrap(),
            "--tbf",
            frequency_hz,
            "--amplitude",
            amplitude_bl,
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
    let _ = std::fs::remove_dir_all(&dir);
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

#[test]
fn braking_is_limited_by_the_driver_as_the_page_says_at_its_limit_and_under_it() {
    // 3 Hz, 0.2 BL: braking, the bare speed-torque line gives 1.85 N m, 1.67 times the stall
    // torque. Clipped at the stall torque and at 0.8 N m (a driver that caps pushing too), in
    // parallel: NumPy takes about a minute for each.
    let runs = [1.11, 0.8].map(|limit| {
        std::thread::spawn(move || {
            (
                limit,
                speeds_with("torque", "3.0", "0.2", "32.5", Some(limit)),
            )
        })
    });
    for run in runs {
        let (allowed, (u_numpy, u_ours, ours)) = run.join().unwrap();
        let peak = ours["swim"]["peak_joint_torque_n_m"].as_f64().unwrap();
        let relative = (u_ours - u_numpy).abs() / u_numpy;
        eprintln!(
            "limit {allowed} N m: U robofish {u_ours:.9} m/s, NumPy {u_numpy:.9} m/s, relative \
             {relative:.1e}; peak torque {peak:.4} N m"
        );
        assert!(
            relative < 1e-6,
            "limit {allowed}: robofish {u_ours} m/s, NumPy {u_numpy} m/s"
        );
        assert!(
            peak <= allowed + 1e-9 && peak > allowed - 0.05,
            "limit {allowed} N m, peak {peak} N m"
        );
    }
}

#[test]
fn the_c_implementation_swims_a_fish_unlike_the_files_at_robofishs_speed() {
    // benches/reference/fish_swim.c, the NumPy model carried to C and extended from the page
    // with the water's scales C_a and C_L and a gait set tick by tick (identify's recovery test
    // swims its hidden fish with it): a fish with another water and servo, at 2 Hz where the
    // torque binds, against `robofish sim --headless` with the same fish file.
    use robofish::config::FishFile;
    use robofish::model::{Param, Vec2};
    use robofish::tracks::run_log::RunLog;
    let dir = std::env::temp_dir().join(format!("robofish-c-reference-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = FishFile::prototype()
        .text
        .replace(
            "normal_drag_coefficient = 1.5",
            "normal_drag_coefficient = 2.2",
        )
        .replace("added_mass_scale = 1.0", "added_mass_scale = 1.7")
        .replace("lighthill_force_scale = 1.0", "lighthill_force_scale = 0.6");
    let fish_path = dir.join("unlike.toml");
    std::fs::write(&fish_path, &text).unwrap();
    let fish = FishFile::load(&fish_path).unwrap().fish;
    assert_eq!(fish.fluid.added_mass_scale, 1.7, "the file's text changed");
    assert_eq!(fish.fluid.lighthill_scale, 0.6, "the file's text changed");
    let rrd = dir.join("run.rrd");
    let o = common::robofish_in(
        &dir,
        &[
            "sim",
            "--headless",
            "--fish",
            fish_path.to_str().unwrap(),
            "--duration",
            "32.5",
            "--tbf",
            "2",
            "--json",
            "--record",
            rrd.to_str().unwrap(),
            "--force",
        ],
    );
    assert!(o.status.success(), "{}", common::output_text(&o));
    let ours: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let u_ours = ours["swim"]["speed_m_s"].as_f64().unwrap();
    let window = [
        ours["swim"]["window_start_s"].as_f64().unwrap(),
        ours["swim"]["window_end_s"].as_f64().unwrap(),
    ];
    let log = RunLog::read(&rrd).unwrap();
    let f = robofish::tracks::run_log::value_at(&log.applied[Param::Frequency.index()], 1.0);
    assert_eq!(f, Some(2.0));
    let swum = common::independent_fish::swim(&fish, &log, (Vec2::zeros(), 0.0));
    // The centre of mass from the midline (each link's centre halfway along it).
    let masses = fish.links.map(|l| l.mass_kg);
    let centre_at = |t: f64| {
        let (_, p) = swum
            .frames
            .iter()
            .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
            .unwrap();
        let centres = [
            (p[0] + p[1]) / 2.0,
            (p[1] + p[2]) / 2.0,
            (p[2] + p[3]) / 2.0,
        ];
        (0..3).map(|i| centres[i] * masses[i]).sum::<Vec2>() / masses.iter().sum::<f64>()
    };
    let u_c = (centre_at(window[1]) - centre_at(window[0])).norm() / (window[1] - window[0]);
    let relative = (u_ours - u_c).abs() / u_c;
    eprintln!(
        "C_n 2.2, C_a 1.7, C_L 0.6 at 2 Hz: U robofish {u_ours:.7} m/s (its batch step), C \
         {u_c:.7} m/s (1/150 s), relative {relative:.1e}"
    );
    // Different steps (the batch step's 10 ms and 6.7 ms here): RK4's error in U is under 1e-4.
    assert!(relative < 2e-4, "robofish {u_ours} m/s, C {u_c} m/s");
    let _ = std::fs::remove_dir_all(&dir);
}
