//! Gait profiles: the shipped ones are valid, each kind of mistake gets its exact error, a
//! session typed in the interface comes back through a profile, headless playback is
//! deterministic, and `from-rrd` recovers what was played.

use crossterm::event::{KeyCode, KeyModifiers};
use robofish::config::FishFile;
use robofish::config::profile::Profile;
use robofish::control::{OperatorCommand, Param};
use robofish::recording::reader::RecordingData;
use robofish::sim::SwimSettings;
use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::harness::Harness;

fn parse(text: &str) -> Result<Profile, String> {
    let f = FishFile::prototype();
    Profile::parse(Path::new("bad.toml"), text, &f.fish, &f.limits).map_err(|e| e.to_string())
}

#[test]
fn every_shipped_profile_is_valid() {
    let f = FishFile::prototype();
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("profiles");
    let mut n = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path
            .file_name()
            .unwrap()
            .to_string_lossy()
            .starts_with("fish-")
        {
            continue;
        }
        Profile::load(&path, &f.fish, &f.limits).unwrap_or_else(|e| panic!("{e}"));
        n += 1;
    }
    assert!(n >= 8, "{n} profiles");
}

#[test]
fn broken_profiles_get_exact_errors() {
    let head = "name = \"x\"\n";
    let cases: &[(&str, &str)] = &[
        (
            "name = \"x\"\n[[keyframe]]\ntime_s = \n",
            "bad.toml:3:10: string values must be quoted, expected literal string",
        ),
        (
            "name = \"x\"\n[[keyframe]]\ntime_s = 0\nspeed = 2\n",
            "bad.toml:4:1: unknown field `speed`, expected one of `time_s`, `frequency_hz`, `tail_amplitude_bl`, `wavelength_m`, `envelope_ratio`, `steering_deg`, `gait`, `guidance`, `heading_deg`",
        ),
        (
            "name = \"x\"\n[[keyframe]]\ntime_s = 10\n[[keyframe]]\ntime_s = 5\n",
            "bad.toml:5:10: keyframe[1].time_s = 5 is not allowed: times must not go backwards: the keyframe before is at 10 s",
        ),
        (
            "name = \"x\"\n[[keyframe]]\ntime_s = 0\nfrequency_hz = 7\n",
            "bad.toml:4:16: keyframe[0].frequency_hz = 7 is not allowed: it must be from 0.05 to 3 Hz (the fish's limits)",
        ),
        (
            "name = \"x\"\n[[keyframe]]\ntime_s = 0\nsteering_deg = -45\n",
            "bad.toml:4:16: keyframe[0].steering_deg = -45 is not allowed: it must be from -20 to 20 deg (the fish's limits)",
        ),
        (
            "name = \"x\"\n[[keyframe]]\ntime_s = 0\ngait = \"crawl\"\n",
            "bad.toml:4:8: keyframe[0].gait = \"crawl\" is not allowed: it must be \"lighthill\" or \"sinusoid\"",
        ),
        (
            "name = \"x\"\ninterpolation = \"cubic\"\n[[keyframe]]\ntime_s = 0\n",
            "bad.toml:2:17: interpolation = \"cubic\" is not allowed: it must be \"hold\" or \"linear\"",
        ),
        (
            "name = \"x\"\n[[keyframe]]\ntime_s = -1\n",
            "bad.toml:3:10: keyframe[0].time_s = -1 is not allowed: it must be a number of seconds, at least 0",
        ),
        (
            "name = \"x\"\nkeyframe = []\n",
            "bad.toml:1:1: keyframe = none is not allowed: a profile needs at least one [[keyframe]]",
        ),
        (
            "[[keyframe]]\ntime_s = 0\n",
            "bad.toml:1:1: missing field `name`",
        ),
    ];
    for (text, expected) in cases {
        let got = parse(text).expect_err(text);
        assert_eq!(&got, expected, "for\n{text}");
    }
    let steep = parse(&format!(
        "{head}[[keyframe]]\ntime_s = 0\ntail_amplitude_bl = 0.25\nwavelength_m = 0.3\n"
    ))
    .unwrap_err();
    assert!(
        steep.starts_with(
            "bad.toml:3:10: keyframe[0] = at 0 s is not allowed: the chord fit cannot follow"
        ),
        "{steep}"
    );
}

/// The closed loop's fields: a route of waypoints, a heading to hold, who steers. Each
/// mistake names the file, line, field and value, and what is allowed.
#[test]
fn the_loop_s_fields_get_exact_errors() {
    let key = "[[keyframe]]\ntime_s = 0\n";
    let cases: &[(String, &str)] = &[
        (
            format!("name = \"x\"\n[route]\nwaypoints_m = []\n{key}"),
            "bad.toml:3:15: route.waypoints_m = 0 waypoints is not allowed: a route has 1 to 1000 waypoints, each [x, y] in tank metres",
        ),
        (
            format!("name = \"x\"\n[route]\nwaypoints_m = [[1, 1], [1, 2, 3]]\n{key}"),
            "bad.toml:3:24: route.waypoints_m[1] = [1, 2, 3] is not allowed: a waypoint is [x, y]: two numbers of tank metres, each within 1000 m of the floor's origin",
        ),
        (
            format!("name = \"x\"\n[route]\nwaypoints_m = [[1e9, 1]]\n{key}"),
            "bad.toml:3:16: route.waypoints_m[0] = [1000000000, 1] is not allowed: a waypoint is [x, y]: two numbers of tank metres, each within 1000 m of the floor's origin",
        ),
        (
            format!("name = \"x\"\n[route]\nwaypoints = [[1, 1]]\n{key}"),
            "bad.toml:3:1: unknown field `waypoints`, expected `waypoints_m`",
        ),
        (
            format!("name = \"x\"\n{key}guidance = \"autopilot\"\n"),
            "bad.toml:4:12: keyframe[0].guidance = \"autopilot\" is not allowed: it must be \"manual\", \"hold\" or \"route\"",
        ),
        (
            format!("name = \"x\"\n{key}heading_deg = 400\n"),
            "bad.toml:4:15: keyframe[0].heading_deg = 400 is not allowed: it must be from -360 to 360 degrees (on the tank's floor, from its X axis toward its Y axis)",
        ),
        (
            format!("name = \"x\"\n{key}guidance = \"route\"\n"),
            "bad.toml:4:12: keyframe[0].guidance = \"route\" is not allowed: the profile has no route: add [route] waypoints_m = [[x, y], ...] in tank metres",
        ),
        (
            format!(
                "name = \"x\"\n[route]\nwaypoints_m = [[1, 1]]\n{key}guidance = \"route\"\nheading_deg = 10\n"
            ),
            "bad.toml:7:15: keyframe[0].heading_deg = 10 with guidance = \"route\" is not allowed: a heading to hold goes with guidance = \"hold\", or alone",
        ),
        (
            format!("name = \"x\"\n{key}heading_deg = 10\nsteering_deg = 5\n"),
            "bad.toml:5:16: keyframe[0].steering_deg = 5 is not allowed: the closed loop steers from this keyframe on (its guidance or heading_deg): leave steering_deg out",
        ),
    ];
    for (text, expected) in cases {
        let got = parse(text).expect_err(text);
        assert_eq!(&got, expected, "for\n{text}");
    }
}

/// A profile with a route and cues survives its own TOML, and the schedule says who steers
/// when.
#[test]
fn a_route_and_its_cues_come_back_through_toml() {
    use robofish::config::profile::{GuidanceCue, Schedule};
    let text = "name = \"square\"\n[route]\nwaypoints_m = [[1.5, 0.5], [2.5, 0.5], [2.5, 1.5]]\n\
                [[keyframe]]\ntime_s = 0\nfrequency_hz = 1.0\n\
                [[keyframe]]\ntime_s = 2\nheading_deg = -90\n\
                [[keyframe]]\ntime_s = 5\nguidance = \"hold\"\n\
                [[keyframe]]\ntime_s = 8\nguidance = \"route\"\n\
                [[keyframe]]\ntime_s = 30\nguidance = \"manual\"\nsteering_deg = 0\n";
    let p = parse(text).unwrap();
    assert_eq!(p.route_m, vec![[1.5, 0.5], [2.5, 0.5], [2.5, 1.5]]);
    assert_eq!(p.uses_the_loop(), Some(1));
    let again = parse(&p.to_toml()).unwrap();
    assert_eq!(again, p, "{}", p.to_toml());
    let s = Schedule::new(&p);
    assert_eq!(s.cue_at(1.0), None);
    assert_eq!(s.cue_at(2.0), Some((1, GuidanceCue::Hold(Some(-90.0)))));
    assert_eq!(s.cue_at(6.0), Some((2, GuidanceCue::Hold(None))));
    assert_eq!(s.cue_at(9.0), Some((3, GuidanceCue::Route)));
    assert_eq!(s.cue_at(31.0), Some((4, GuidanceCue::Manual)));
    // A profile without any of it hands nothing to the loop.
    let plain = parse("name = \"x\"\n[[keyframe]]\ntime_s = 0\n").unwrap();
    assert_eq!(plain.uses_the_loop(), None);
    assert!(plain.route_m.is_empty());
}

/// The targets of each tick, for comparing timelines.
fn changes(timeline: &[SwimSettings]) -> Vec<(usize, Param, f64)> {
    let mut out = vec![];
    for (k, w) in timeline.windows(2).enumerate() {
        for p in Param::ALL {
            if (p.get(&w[1]) - p.get(&w[0])).abs() > 1e-12 {
                out.push((k + 1, p, p.get(&w[1])));
            }
        }
    }
    out
}

#[test]
fn keys_typed_in_the_interface_come_back_through_a_profile() {
    // An operator arms, starts recording, and tunes.
    let mut h = Harness::new();
    h.press('a');
    h.press('y');
    h.run(10);
    assert!(h.press('r').is_empty());
    let mut typed = vec![];
    let record = |h: &mut Harness, ticks: usize, typed: &mut Vec<SwimSettings>| {
        for _ in 0..ticks {
            h.run(1);
            typed.push(*h.stepper.controller().target());
        }
    };
    record(&mut h, 50, &mut typed);
    h.key(KeyCode::Up, KeyModifiers::NONE);
    record(&mut h, 100, &mut typed);
    h.press(']');
    h.press(']');
    record(&mut h, 100, &mut typed);
    h.key(KeyCode::Left, KeyModifiers::SHIFT);
    record(&mut h, 150, &mut typed);
    h.press('.');
    record(&mut h, 60, &mut typed);
    let profile = h.saved_profile_on('r');
    assert_eq!(profile.keyframes.len(), 5, "{profile:?}");

    // The file, read back and validated like any other.
    let text = profile.to_toml();
    let f = FishFile::prototype();
    let parsed = Profile::parse(Path::new("session.toml"), &text, &f.fish, &f.limits).unwrap();

    // Played on a fresh fish in the same state.
    let mut g = Harness::new();
    g.press('a');
    g.press('y');
    g.run(10);
    g.stepper.apply(OperatorCommand::Play {
        profile: Box::new(parsed),
        speed: 1.0,
        looped: false,
    });
    let mut played = vec![];
    for _ in 0..typed.len() {
        g.run(1);
        played.push(*g.stepper.controller().target());
    }
    let (a, b) = (changes(&typed), changes(&played));
    assert_eq!(a.len(), 4, "{a:?}");
    assert_eq!(a.len(), b.len(), "typed {a:?}\nplayed {b:?}");
    for ((ka, pa, va), (kb, pb, vb)) in a.iter().zip(&b) {
        assert_eq!(pa, pb);
        assert!((va - vb).abs() < 1e-9, "{pa:?}: {va} vs {vb}");
        assert!(
            ka.abs_diff(*kb) <= 1,
            "{pa:?} changed at tick {ka} typed, {kb} played"
        );
    }
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("robofish-prof-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn play_headless(profile: &str, rrd: &Path) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_robofish"))
        .args([
            "play",
            profile,
            "--headless",
            "--record",
            rrd.to_str().unwrap(),
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn headless_playback_is_deterministic_and_reports() {
    let (a, b) = (temp("a.rrd"), temp("b.rrd"));
    let out = play_headless("profiles/turn.toml", &a);
    assert!(out.contains("profile 'turn' finished"), "{out}");
    assert!(out.contains("swimming speed U"), "{out}");
    play_headless("profiles/turn.toml", &b);
    let (ra, rb) = (
        RecordingData::read(&a).unwrap(),
        RecordingData::read(&b).unwrap(),
    );
    // Each series at the rate it is recorded: the joints every tick, the heading at 20 Hz, the
    // centre of mass once a second.
    for (entity, instance, rows) in [
        ("/state/x_m", 0, 40),
        ("/state/y_m", 0, 40),
        ("/state/heading_deg", 0, 700),
        ("/joints/angle_deg", 1, 2000),
        ("/joints/angle_deg", 2, 2000),
    ] {
        let (sa, sb) = (
            ra.scalars_at(entity, instance, "tick"),
            rb.scalars_at(entity, instance, "tick"),
        );
        assert!(sa.len() > rows, "{entity}: {} rows", sa.len());
        assert_eq!(sa, sb, "{entity} differs between two runs");
    }
}

#[test]
fn from_rrd_recovers_the_profile_that_was_played() {
    let rrd = temp("played.rrd");
    play_headless("profiles/sprint.toml", &rrd);
    let out = temp("recovered.toml");
    let o = Command::new(env!("CARGO_BIN_EXE_robofish"))
        .args([
            "profile",
            "from-rrd",
            rrd.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let f = FishFile::prototype();
    let original = Profile::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("profiles/sprint.toml"),
        &f.fish,
        &f.limits,
    )
    .unwrap();
    let recovered = Profile::load(&out, &f.fish, &f.limits).unwrap();
    let base = SwimSettings::defaults(&f.fish);
    // The same schedule to within one control tick (20 ms).
    for k in 0..2000 {
        let t = k as f64 * 0.02;
        let want = original.settings_at(t, &base);
        let near = [-0.02, 0.0, 0.02].map(|d| recovered.settings_at((t + d).max(0.0), &base));
        assert!(
            near.contains(&want),
            "at {t} s: {want:?} not within a tick of the recovered profile"
        );
    }
    assert!((recovered.duration_s() - original.duration_s()).abs() <= 0.04);
}
