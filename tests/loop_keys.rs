//! The closed loop driven through the interface's own update, on a simulated fish whose own
//! pose is fed to the loop: `T` and a typed heading, and a profile's cues handing the
//! steering to the loop and back (docs/navigation.md, "From a profile").

mod common;

use common::harness::Harness;
use crossterm::event::{KeyCode, KeyModifiers};
use robofish::config::FishFile;
use robofish::config::profile::Profile;
use robofish::control::guidance::Mode as LoopMode;
use robofish::model::angle::wrap_angle;
use robofish::tui::app::{Effect, Mode};
use robofish::tui::guidance_state::LiveGuidance;
use std::path::Path;

/// An interface with the closed loop (no fence: a floor without walls), fed exact poses.
fn with_the_loop() -> Harness {
    let mut h = Harness::new();
    let fish = FishFile::prototype().fish;
    h.app.guidance = Some(LiveGuidance::new(&fish, None, vec![]).unwrap());
    h.poses_to_the_loop = true;
    h
}

fn arm(h: &mut Harness) {
    h.press('a');
    h.press('y');
    h.run(25);
}

fn loop_mode(h: &Harness) -> LoopMode {
    h.app.guidance.as_ref().unwrap().mode().clone()
}

fn logged(h: &Harness, needle: &str) -> bool {
    h.app.events.iter().any(|l| l.text.contains(needle))
}

fn notes(effects: &[Effect]) -> Vec<String> {
    effects
        .iter()
        .filter_map(|e| match e {
            Effect::Note(_, t) => Some(t.clone()),
            _ => None,
        })
        .collect()
}

/// The steering the control loop steers to now (deg).
fn target_steering_deg(h: &Harness) -> f64 {
    h.app
        .latest
        .as_ref()
        .unwrap()
        .target
        .steering_rad
        .to_degrees()
}

fn type_text(h: &mut Harness, text: &str) {
    for c in text.chars() {
        h.press(c);
    }
}

#[test]
fn a_typed_heading_is_held_and_a_wrong_one_is_refused_in_the_prompt() {
    let mut h = with_the_loop();
    // Disarmed, the prompt does not open: the loop steers a swimming fish.
    h.press('T');
    assert_eq!(h.app.mode, Mode::Normal);
    assert!(logged(&h, "arm first"));
    arm(&mut h);
    h.press('T');
    assert_eq!(h.app.mode, Mode::TypeHeading(String::new()));
    let screen = h.screen(80, 24);
    assert!(screen.contains("Heading to hold, deg:"), "{screen}");
    // Letters are not a number: ignored. Backspace takes the last character back.
    type_text(&mut h, "4x00");
    h.key(KeyCode::Backspace, KeyModifiers::NONE);
    assert_eq!(h.app.mode, Mode::TypeHeading("40".into()));
    type_text(&mut h, "00");
    h.key(KeyCode::Enter, KeyModifiers::NONE);
    // 4000 degrees: told what is allowed, the prompt stays for a correction.
    assert!(logged(&h, "heading '4000': type degrees from -360 to 360"));
    assert_eq!(h.app.mode, Mode::TypeHeading("4000".into()));
    for _ in 0..4 {
        h.key(KeyCode::Backspace, KeyModifiers::NONE);
    }
    // An exponent is echoed as typed when it is refused, not with its `e` dropped.
    type_text(&mut h, "1e999");
    h.key(KeyCode::Enter, KeyModifiers::NONE);
    assert!(logged(&h, "heading '1e999': type degrees from -360 to 360"));
    for _ in 0..5 {
        h.key(KeyCode::Backspace, KeyModifiers::NONE);
    }
    type_text(&mut h, "-90");
    let effects = h.key(KeyCode::Enter, KeyModifiers::NONE);
    assert_eq!(h.app.mode, Mode::Normal);
    assert_eq!(notes(&effects), vec!["loop: HOLD -90 deg".to_string()]);
    assert_eq!(
        loop_mode(&h),
        LoopMode::HeadingHold {
            heading_rad: -90f64.to_radians()
        }
    );
    // The loop turns the fish to it: its heading averaged over a beat ends near -90 deg.
    h.run(25 * 50);
    let physics = h.app.latest.as_ref().unwrap().telemetry.physics.unwrap();
    let off_deg = wrap_angle(physics.heading_rad + 90f64.to_radians()).to_degrees();
    assert!(
        off_deg.abs() < 20.0,
        "{off_deg:.1} deg off after 25 s of holding -90"
    );
    // Esc leaves the prompt without touching the loop; Space in the prompt is E-STOP.
    h.press('T');
    h.key(KeyCode::Esc, KeyModifiers::NONE);
    assert_eq!(h.app.mode, Mode::Normal);
    assert!(matches!(loop_mode(&h), LoopMode::HeadingHold { .. }));
    h.press('T');
    type_text(&mut h, "1");
    h.press(' ');
    assert_eq!(h.app.mode, Mode::Normal);
    assert_eq!(loop_mode(&h), LoopMode::Manual);
    // Ctrl-C in the prompt asks to quit while armed, as everywhere.
    h.run(5);
    arm(&mut h);
    h.press('T');
    h.key(KeyCode::Char('c'), KeyModifiers::CONTROL);
    assert_eq!(h.app.mode, Mode::ConfirmQuit);
}

#[test]
fn a_profile_s_cues_engage_the_loop_and_give_the_steering_back() {
    let mut h = with_the_loop();
    let file = FishFile::prototype();
    let text = "name = \"cued\"\n[route]\nwaypoints_m = [[3, 3]]\n\
                [[keyframe]]\ntime_s = 0\nsteering_deg = 4\n\
                [[keyframe]]\ntime_s = 1\nheading_deg = 45\n\
                [[keyframe]]\ntime_s = 4\nguidance = \"route\"\n\
                [[keyframe]]\ntime_s = 7\nguidance = \"manual\"\nsteering_deg = -3\n\
                [[keyframe]]\ntime_s = 9\n";
    let profile = Profile::parse(Path::new("cued.toml"), text, &file.fish, &file.limits).unwrap();
    h.app.pending_profile = Some((profile, 1.0, false));
    arm(&mut h);
    assert!(h.app.latest.as_ref().unwrap().playback.is_some());
    assert_eq!(loop_mode(&h), LoopMode::Manual);
    h.run(50);
    assert!(
        matches!(loop_mode(&h), LoopMode::HeadingHold { heading_rad } if (heading_rad - 45f64.to_radians()).abs() < 1e-9),
        "{:?}",
        loop_mode(&h)
    );
    assert!(logged(&h, "loop: HOLD 45 deg (profile keyframe 1)"));
    // The loop steers, and the profile plays on.
    let steering = target_steering_deg(&h);
    assert!((steering - 4.0).abs() > 0.1, "the loop never steered");
    assert!(h.app.latest.as_ref().unwrap().playback.is_some());
    h.run(150);
    assert!(
        matches!(loop_mode(&h), LoopMode::Route { ref waypoints, next: 0 } if waypoints == &vec![[3.0, 3.0]]),
        "{:?}",
        loop_mode(&h)
    );
    assert!(logged(&h, "(profile keyframe 2)"));
    h.run(150);
    assert_eq!(loop_mode(&h), LoopMode::Manual);
    assert!(logged(&h, "-> MANUAL (profile keyframe 3)"));
    h.run(5);
    let steering = target_steering_deg(&h);
    assert!((steering + 3.0).abs() < 1e-6, "steering {steering}");
    // The profile ends at its last keyframe, at 9 s.
    h.run(100);
    assert!(h.app.latest.as_ref().unwrap().playback.is_none());
}

#[test]
fn an_operator_key_during_a_cued_hold_ends_the_hold_and_the_profile() {
    let mut h = with_the_loop();
    let file = FishFile::prototype();
    let text = "name = \"held\"\n[[keyframe]]\ntime_s = 0\n\
                [[keyframe]]\ntime_s = 0.5\nguidance = \"hold\"\n\
                [[keyframe]]\ntime_s = 30\n";
    let profile = Profile::parse(Path::new("held.toml"), text, &file.fish, &file.limits).unwrap();
    h.app.pending_profile = Some((profile, 1.0, false));
    arm(&mut h);
    h.run(50);
    assert!(matches!(loop_mode(&h), LoopMode::HeadingHold { .. }));
    h.key(KeyCode::Left, KeyModifiers::NONE);
    h.run(2);
    assert_eq!(loop_mode(&h), LoopMode::Manual);
    assert!(logged(&h, "-> MANUAL (the operator's key)"));
    assert!(h.app.latest.as_ref().unwrap().playback.is_none());
    assert!(logged(&h, "operator took over from profile 'held'"));
}

#[test]
fn engaging_the_loop_in_a_walled_tank_never_waits_for_the_gaits_escapes() {
    // A 6 x 4 m tank, the fish 1 m in from its wall heading along it.
    let mut h = Harness::new();
    let fish = FishFile::prototype().fish;
    let fence = robofish::control::geofence::Geofence::of_floor((6.0, 4.0), 0.15);
    h.app.guidance = Some(LiveGuidance::new(&fish, Some(fence), vec![[5.0, 2.0]]).unwrap());
    h.poses_to_the_loop = true;
    h.pose_offset_m = [1.0, 2.0];
    arm(&mut h);
    // A new gait (TBF up a step): its escapes are swum in the background from the next tick.
    h.key(KeyCode::Up, KeyModifiers::NONE);
    h.run(2);
    // The loop engages on the key, whether or not they have come.
    h.press('G');
    assert!(
        matches!(loop_mode(&h), LoopMode::Route { .. }),
        "{:?}",
        loop_mode(&h)
    );
    // Once they have come (waited for as an event, not a time), the fence judges with them.
    h.app.guidance.as_mut().unwrap().finish_escapes();
    h.run(1);
    let latest = h.app.latest.clone().unwrap();
    assert!(latest.target.frequency_hz > fish.default_gait.frequency_hz);
    assert!(h.app.guidance.as_ref().unwrap().escapes_current(&latest));
    assert!(matches!(loop_mode(&h), LoopMode::Route { .. }));
}
