//! The fish description file: the shipped one matches the model's prototype, and each kind of
//! mistake is an error naming the file, the line, the key and the value.

use robofish::config::FishFile;
use robofish::config::fish_file::PROTOTYPE_TOML;
use robofish::model::Fish;
use std::path::Path;

fn parse_with(from: &str, to: &str) -> String {
    assert!(
        PROTOTYPE_TOML.contains(from),
        "the shipped file has no '{from}'"
    );
    let text = PROTOTYPE_TOML.replacen(from, to, 1);
    FishFile::parse(Path::new("fish.toml"), &text)
        .expect_err("the edited file must be refused")
        .to_string()
}

fn line_of(needle: &str) -> usize {
    PROTOTYPE_TOML
        .lines()
        .position(|l| l.contains(needle))
        .expect("needle in file")
        + 1
}

#[test]
fn the_shipped_file_is_the_models_prototype() {
    let file = FishFile::prototype();
    assert_eq!(file.fish, Fish::prototype());
    assert_eq!(file.dt_s, 1e-3);
    assert_eq!(file.calibration[0].center_us, 1500.0);
    assert!(file.presets.iter().any(|p| p.name == "cruise"));
    // The file on disk is the one built in.
    let on_disk = FishFile::load(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("profiles/fish-74cm.toml")
            .as_path(),
    )
    .unwrap();
    assert_eq!(on_disk.fish, file.fish);
}

#[test]
fn a_negative_length_names_the_key_the_value_and_the_line() {
    let line = line_of("length_m = 0.22");
    let e = parse_with("length_m = 0.22", "length_m = -0.22");
    assert_eq!(
        e,
        format!(
            "fish.toml:{line}:12: body.length_m = -0.22 is not allowed: it must be from 0.02 to 3 metres"
        )
    );
}

#[test]
fn a_zero_mass_is_refused() {
    let line = line_of("mass_kg = 0.7");
    let e = parse_with("mass_kg = 0.7", "mass_kg = 0");
    assert_eq!(
        e,
        format!(
            "fish.toml:{line}:11: tail.mass_kg = 0 is not allowed: it must be from 0.01 to 200 kilograms"
        )
    );
}

#[test]
fn a_nan_is_refused() {
    let line = line_of("span_m = 0.20");
    let e = parse_with("span_m = 0.20", "span_m = nan");
    assert_eq!(
        e,
        format!(
            "fish.toml:{line}:10: fin.span_m = NaN is not allowed: it must be from 0 to 1.5 metres"
        )
    );
}

#[test]
fn an_unknown_key_is_refused_with_the_keys_allowed() {
    let line = line_of("density_kg_m3");
    let e = parse_with(
        "density_kg_m3 = 1000.0",
        "density_kg_m3 = 1000.0\nviscosity = 1e-3",
    );
    assert!(
        e.starts_with(&format!(
            "fish.toml:{}:1: unknown field `viscosity`",
            line + 1
        )),
        "{e}"
    );
    assert!(e.contains("density_kg_m3"), "{e}");
}

#[test]
fn a_min_pulse_above_the_max_is_refused() {
    let line = line_of("min_us = 900");
    let e = parse_with("min_us = 900", "min_us = 2200");
    assert_eq!(
        e,
        format!(
            "fish.toml:{line}:10: servo_calibration[0].min_us = 2200 is not allowed: it must be below max_us = 2100"
        )
    );
}

#[test]
fn a_missing_section_and_a_wrong_type_are_located() {
    let e = parse_with("[fin]\nspan_m = 0.20\n", "");
    assert!(e.contains("missing field `fin`"), "{e}");
    let line = line_of("limit_deg = 60.0");
    let e = parse_with("limit_deg = 60.0", "limit_deg = \"sixty\"");
    assert!(
        e.starts_with(&format!(
            "fish.toml:{line}:13: joints.limit_deg: invalid type"
        )),
        "{e}"
    );
}

#[test]
fn a_default_gait_the_chord_fit_cannot_follow_is_refused() {
    let e = parse_with(
        "tail_amplitude_bl = 0.10\nwavelength_m = 1.0",
        "tail_amplitude_bl = 0.25\nwavelength_m = 0.3",
    );
    assert!(
        e.contains("gait.tail_amplitude_bl = 0.25 is not allowed: the chord fit cannot follow"),
        "{e}"
    );
}

#[test]
fn a_missing_file_says_so() {
    let e = FishFile::load(Path::new("/nonexistent/fish.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("/nonexistent/fish.toml: cannot read the file"),
        "{e}"
    );
}

#[test]
fn a_servo_dead_time_out_of_range_is_refused_and_an_absent_one_is_none() {
    let line = line_of("dead_time_s = 0.0115");
    let e = parse_with("dead_time_s = 0.0115", "dead_time_s = -0.01");
    assert_eq!(
        e,
        format!(
            "fish.toml:{line}:15: servo.dead_time_s = -0.01 is not allowed: it must be from 0 to 0.5 seconds"
        )
    );
    let e = parse_with("dead_time_s = 0.0115", "dead_time_s = \"soon\"");
    assert!(
        e.starts_with(&format!(
            "fish.toml:{line}:15: servo.dead_time_s: invalid type"
        )),
        "{e}"
    );
    let text = PROTOTYPE_TOML.replacen("dead_time_s = 0.0115", "", 1);
    let file = FishFile::parse(Path::new("fish.toml"), &text).unwrap();
    assert_eq!(file.fish.servo.dead_time_s, 0.0);
}

#[test]
fn a_servo_drivers_torque_limit_is_read_checked_and_none_when_absent() {
    assert_eq!(FishFile::prototype().fish.servo.max_torque_n_m, None);
    let commented = "# max_torque_n_m = 1.11";
    let line = line_of(commented);
    let text = PROTOTYPE_TOML.replacen(commented, "max_torque_n_m = 1.5", 1);
    let file = FishFile::parse(Path::new("fish.toml"), &text).unwrap();
    assert_eq!(file.fish.servo.max_torque_n_m, Some(1.5));
    let e = parse_with(commented, "max_torque_n_m = 0");
    assert_eq!(
        e,
        format!(
            "fish.toml:{line}:18: servo.max_torque_n_m = 0 is not allowed: it must be from 0.001 to 1000 N m"
        )
    );
}

#[test]
fn a_fence_bias_below_the_navigation_s_or_past_the_joints_is_refused() {
    let line = line_of("fence_bias_deg = 35.0");
    for (bad, why) in [
        (
            "10.0",
            "it must be from steering.max_bias_deg (20) to the joint limit, 60 degrees",
        ),
        (
            "75.0",
            "it must be from steering.max_bias_deg (20) to the joint limit, 60 degrees",
        ),
    ] {
        let e = parse_with("fence_bias_deg = 35.0", &format!("fence_bias_deg = {bad}"));
        assert!(
            e.starts_with(&format!("fish.toml:{line}:")) && e.contains("steering.fence_bias_deg"),
            "{e}"
        );
        assert!(e.ends_with(why), "{e}");
    }
    // Absent, it is navigation's own.
    let text = PROTOTYPE_TOML.replacen("fence_bias_deg = 35.0\n", "", 1);
    let f = FishFile::parse(Path::new("fish.toml"), &text).unwrap();
    assert_eq!(f.fish.steering.fence_bias_rad, f.fish.steering.max_bias_rad);
}
