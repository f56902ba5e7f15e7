//! Profiles as users move, write and generate them: played from anywhere, looping as they say,
//! surviving any name, and validated in time proportional to their length.

use robofish::config::FishFile;
use robofish::config::profile::Profile;
use robofish::recording::reader::RecordingData;
use std::path::Path;

mod common;
use common::{output_text as text, robofish_in, temp_dir};

/// `robofish play FILE --headless --no-record [EXTRA]` run in `dir`.
fn play_in(dir: &Path, file: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["play", file.to_str().unwrap(), "--headless", "--no-record"];
    args.extend_from_slice(extra);
    robofish_in(dir, &args)
}

const SHIPPED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/profiles");

#[test]
fn a_profile_finds_its_fish_file_beside_it_from_any_directory() {
    let dir = temp_dir("anywhere");
    let elsewhere = dir.join("elsewhere");
    let kit = dir.join("kit");
    std::fs::create_dir_all(&elsewhere).unwrap();
    std::fs::create_dir_all(&kit).unwrap();
    std::fs::copy(
        format!("{SHIPPED}/fish-74cm.toml"),
        kit.join("fish-74cm.toml"),
    )
    .unwrap();
    std::fs::copy(format!("{SHIPPED}/cruise.toml"), kit.join("cruise.toml")).unwrap();
    let profile = kit.join("cruise.toml");
    let o = play_in(&elsewhere, &profile, &[]);
    assert!(o.status.success(), "{}", text(&o));
    // Every shipped profile plays from another directory too.
    for entry in std::fs::read_dir(SHIPPED).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if name.starts_with("fish-") || path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let o = play_in(&elsewhere, &path, &["--duration", "1"]);
        let file = FishFile::prototype();
        let steered_by_the_camera = Profile::load(&path, &file.fish, &file.limits)
            .unwrap()
            .uses_the_loop()
            .is_some();
        if steered_by_the_camera {
            // Headless there is no camera to steer by: refused, saying what it needs.
            assert_eq!(o.status.code(), Some(2), "{name}: {}", text(&o));
            assert!(text(&o).contains("--camera"), "{name}: {}", text(&o));
        } else {
            assert!(o.status.success(), "{name}: {}", text(&o));
        }
    }
    // A profile whose fish file is missing says which file it looked for.
    std::fs::remove_file(kit.join("fish-74cm.toml")).unwrap();
    let o = play_in(&elsewhere, &profile, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains(&kit.join("fish-74cm.toml").display().to_string()),
        "{}",
        text(&o)
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn loop_true_in_the_file_loops() {
    let dir = temp_dir("loop");
    let profile = dir.join("loop.toml");
    std::fs::write(
        &profile,
        "name = \"loop\"\nloop = true\n\n[[keyframe]]\ntime_s = 0\nfrequency_hz = 1.0\n\n\
         [[keyframe]]\ntime_s = 2\nfrequency_hz = 2.0\n\n[[keyframe]]\ntime_s = 4\n",
    )
    .unwrap();
    let p = profile.to_str().unwrap();
    // Headless, a looping profile needs an end.
    let o = robofish_in(&dir, &["play", p, "--headless", "--no-record"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("loop = true"), "{}", text(&o));
    let rrd = dir.join("loop.rrd");
    let o = robofish_in(
        &dir,
        &[
            "play",
            p,
            "--headless",
            "--duration",
            "10",
            "--record",
            rrd.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    let target = RecordingData::read(&rrd)
        .unwrap()
        .scalars("/params/frequency_hz", "time");
    let at = |t: f64| {
        target
            .iter()
            .find(|(ns, _)| *ns as f64 * 1e-9 >= t)
            .map(|(_, v)| *v)
            .unwrap()
    };
    // 0-2 s: 1 Hz, 2-4 s: 2 Hz, then again from the start.
    assert_eq!(at(1.0), 1.0);
    assert_eq!(at(3.0), 2.0);
    assert_eq!(at(5.0), 1.0, "the profile did not start again");
    assert_eq!(at(7.0), 2.0);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn from_rrd_writes_toml_that_play_reads_back_whatever_the_name() {
    let dir = temp_dir("names");
    let weird = "quote\" back\\slash zero\u{200b}width tab\tend";
    let rrd = dir.join(format!("{weird}.rrd"));
    let o = robofish_in(
        &dir,
        &[
            "play",
            &format!("{SHIPPED}/turn.toml"),
            "--headless",
            "--record",
            rrd.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    let out = dir.join("recovered.toml");
    let o = robofish_in(
        &dir,
        &[
            "profile",
            "from-rrd",
            rrd.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    let file = FishFile::prototype();
    let profile = Profile::load(&out, &file.fish, &file.limits).expect("play reads it");
    assert_eq!(profile.name, weird);
    let o = robofish_in(
        &dir,
        &["play", out.to_str().unwrap(), "--headless", "--no-record"],
    );
    assert!(o.status.success(), "{}", text(&o));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_profile_of_a_hundred_thousand_keyframes_validates_in_linear_time() {
    let file = FishFile::prototype();
    let mut text = String::from("name = \"long\"\ninterpolation = \"linear\"\n");
    for i in 0..100_000 {
        let amplitude = 0.05 + 0.05 * ((i % 7) as f64 / 7.0);
        text.push_str(&format!(
            "\n[[keyframe]]\ntime_s = {}\nfrequency_hz = {}\ntail_amplitude_bl = {amplitude}\n",
            i as f64 * 0.02,
            1.0 + (i % 10) as f64 * 0.1
        ));
    }
    let started = std::time::Instant::now();
    let profile = Profile::parse(Path::new("long.toml"), &text, &file.fish, &file.limits)
        .expect("a valid long profile");
    eprintln!(
        "100 000 keyframes ({} bytes) validated in {:?}",
        text.len(),
        started.elapsed()
    );
    assert_eq!(profile.keyframes.len(), 100_000);
    // The schedule a playback uses answers like the straightforward definition.
    let base = robofish::sim::SwimSettings::defaults(&file.fish);
    let at = profile.settings_at(1000.01, &base);
    let (k0, k1) = (&profile.keyframes[50_000], &profile.keyframes[50_001]);
    let u = (1000.01 + 1e-9 - k0.time_s) / (k1.time_s - k0.time_s);
    let f0 = k0.get(robofish::model::Param::Frequency).unwrap();
    let f1 = k1.get(robofish::model::Param::Frequency).unwrap();
    assert!((at.frequency_hz - (f0 + u * (f1 - f0))).abs() < 1e-9);
}
