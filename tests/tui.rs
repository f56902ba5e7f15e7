//! The interface without a terminal: every key's action and effect on the state, and snapshots
//! of the screen drawn on ratatui's `TestBackend`.

use crossterm::event::{KeyCode, KeyModifiers};
use robofish::control::{OperatorCommand, Param, Safety};
use robofish::model::{GaitKind, HydroModel};
use robofish::tui::app::{Effect, Mode};

mod common;
use common::harness::Harness;

fn sent(effects: &[Effect]) -> Vec<OperatorCommand> {
    effects
        .iter()
        .filter_map(|e| match e {
            Effect::Send(c) => Some(c.clone()),
            Effect::Quit
            | Effect::SaveProfile(_)
            | Effect::WriteCalibration(_)
            | Effect::Note(..)
            | Effect::Record(_) => None,
        })
        .collect()
}

#[test]
fn every_parameter_key_adjusts_its_parameter() {
    let cases: &[(KeyCode, KeyModifiers, Param, f64)] = &[
        (KeyCode::Up, KeyModifiers::NONE, Param::Frequency, 0.05),
        (KeyCode::Down, KeyModifiers::NONE, Param::Frequency, -0.05),
        (KeyCode::PageUp, KeyModifiers::NONE, Param::Frequency, 0.25),
        (
            KeyCode::PageDown,
            KeyModifiers::NONE,
            Param::Frequency,
            -0.25,
        ),
        (
            KeyCode::Char(']'),
            KeyModifiers::NONE,
            Param::Amplitude,
            0.005,
        ),
        (
            KeyCode::Char('['),
            KeyModifiers::NONE,
            Param::Amplitude,
            -0.005,
        ),
        (
            KeyCode::Char('}'),
            KeyModifiers::NONE,
            Param::Amplitude,
            0.02,
        ),
        (
            KeyCode::Char('{'),
            KeyModifiers::NONE,
            Param::Amplitude,
            -0.02,
        ),
        (
            KeyCode::Char('.'),
            KeyModifiers::NONE,
            Param::Wavelength,
            0.05,
        ),
        (
            KeyCode::Char(','),
            KeyModifiers::NONE,
            Param::Wavelength,
            -0.05,
        ),
        (
            KeyCode::Char('>'),
            KeyModifiers::NONE,
            Param::Wavelength,
            0.25,
        ),
        (
            KeyCode::Char('<'),
            KeyModifiers::NONE,
            Param::Wavelength,
            -0.25,
        ),
        (
            KeyCode::Char('E'),
            KeyModifiers::NONE,
            Param::EnvelopeRatio,
            0.02,
        ),
        (
            KeyCode::Char('e'),
            KeyModifiers::NONE,
            Param::EnvelopeRatio,
            -0.02,
        ),
        (KeyCode::Left, KeyModifiers::NONE, Param::Steering, 1.0),
        (KeyCode::Right, KeyModifiers::NONE, Param::Steering, -1.0),
        (KeyCode::Left, KeyModifiers::SHIFT, Param::Steering, 5.0),
        (KeyCode::Right, KeyModifiers::SHIFT, Param::Steering, -5.0),
    ];
    for &(code, modifiers, param, delta) in cases {
        let mut h = Harness::new();
        // Move away from the lower limits first so that every step can be seen.
        h.stepper.apply(OperatorCommand::Set {
            param: Param::EnvelopeRatio,
            value: 0.5,
        });
        h.run(1);
        let before = param.get(h.stepper.controller().target());
        let effects = h.key(code, modifiers);
        assert_eq!(
            sent(&effects),
            vec![OperatorCommand::Adjust { param, delta }],
            "{code:?}"
        );
        h.run(1);
        let after = param.get(h.stepper.controller().target());
        assert!(
            (after - before - delta).abs() < 1e-9,
            "{code:?}: {before} -> {after}"
        );
        assert!(h.app.events.back().unwrap().text.contains(param.name()));
    }
}

#[test]
fn centre_gait_hydro_and_presets() {
    let mut h = Harness::new();
    h.key(KeyCode::Left, KeyModifiers::SHIFT);
    h.run(1);
    assert_eq!(
        h.stepper
            .controller()
            .target()
            .steering_rad
            .to_degrees()
            .round(),
        5.0
    );
    h.press('c');
    h.run(1);
    assert_eq!(h.stepper.controller().target().steering_rad, 0.0);
    assert_eq!(sent(&h.press('g')), vec![OperatorCommand::SwitchGait]);
    h.run(1);
    assert_eq!(h.stepper.controller().target().gait, GaitKind::Sinusoid);
    assert_eq!(
        sent(&h.press('h')),
        vec![OperatorCommand::SetHydro(HydroModel::Resistive)]
    );
    h.run(1);
    assert_eq!(h.app.hydro(), HydroModel::Resistive);
    // Preset 3 is "sprint" in the shipped fish file.
    let effects = h.press('3');
    assert!(matches!(&sent(&effects)[0], OperatorCommand::Preset(p) if p.name == "sprint"));
    h.run(1);
    assert_eq!(h.stepper.controller().target().frequency_hz, 1.6);
    // A preset that does not exist says so.
    assert!(h.press('9').is_empty());
    assert!(h.app.events.back().unwrap().text.contains("no preset 9"));
}

#[test]
fn arming_asks_first_and_disarming_does_not() {
    let mut h = Harness::new();
    assert!(h.press('a').is_empty());
    assert_eq!(h.app.mode, Mode::ConfirmArm);
    // Other keys do nothing while the question is open.
    assert!(h.key(KeyCode::Up, KeyModifiers::NONE).is_empty());
    assert!(h.press('n').is_empty());
    assert_eq!(h.app.mode, Mode::Normal);
    h.press('a');
    assert_eq!(sent(&h.press('y')), vec![OperatorCommand::Arm]);
    h.run(1);
    assert_eq!(h.app.safety(), Safety::Armed);
    assert_eq!(sent(&h.press('d')), vec![OperatorCommand::Disarm]);
    h.run(1);
    assert_eq!(h.app.safety(), Safety::Disarmed);
}

#[test]
fn space_stops_everything_in_every_mode() {
    for setup in ["normal", "help", "confirm-arm", "confirm-quit"] {
        let mut h = Harness::new();
        h.press('a');
        h.press('y');
        h.run(100);
        match setup {
            "help" => {
                h.press('?');
            }
            "confirm-arm" => {
                h.stepper.apply(OperatorCommand::Disarm);
                h.run(1);
                h.press('a');
            }
            "confirm-quit" => {
                h.press('q');
            }
            _ => {}
        }
        let effects = h.press(' ');
        assert_eq!(sent(&effects), vec![OperatorCommand::EStop], "{setup}");
        h.run(1);
        assert_eq!(h.app.safety(), Safety::EStopped, "{setup}");
        let s = h.app.latest.as_ref().unwrap();
        assert_eq!(s.applied.tail_amplitude_bl, 0.0, "{setup}");
        assert!(h.app.events.iter().any(|e| e.text.starts_with("E-STOP")));
    }
}

fn chars(text: &str) -> Vec<crossterm::event::KeyEvent> {
    text.chars()
        .map(|c| crossterm::event::KeyEvent::new(KeyCode::Char(c), KeyModifiers::NONE))
        .collect()
}

#[test]
fn keys_that_arrive_together_are_read_in_the_mode_the_keys_before_them_left() {
    let mut h = Harness::new();
    let effects = h.keys_at_once(&chars("ay"));
    assert_eq!(sent(&effects), vec![OperatorCommand::Arm]);
    h.run(1);
    assert_eq!(h.app.safety(), Safety::Armed);
}

#[test]
fn space_in_a_storm_of_keys_goes_first_and_the_keys_before_it_are_dropped() {
    let mut h = Harness::new();
    h.press('a');
    h.press('y');
    h.run(50);
    let mut storm = chars(&"][".repeat(5_000));
    storm.extend(chars(" ]"));
    let effects = h.keys_at_once(&storm);
    let commands = sent(&effects);
    // The stop first; of the storm only the key typed after Space is left.
    assert_eq!(commands[0], OperatorCommand::EStop);
    assert_eq!(
        commands[1..],
        [OperatorCommand::Adjust {
            param: Param::Amplitude,
            delta: 0.005
        }]
    );
    assert!(
        h.app.events.iter().any(
            |e| e.warning && e.text == "E-STOP first: 10000 keys queued before it were dropped"
        ),
        "{:?}",
        h.app.events
    );
    h.run(1);
    assert_eq!(h.app.safety(), Safety::EStopped);
}

#[test]
fn a_paste_changes_nothing_and_says_so() {
    let mut h = Harness::new();
    let before = h.app.latest.as_ref().unwrap().target;
    h.app.on_paste(4_000);
    h.run(2);
    assert_eq!(h.app.latest.as_ref().unwrap().target, before);
    assert!(
        h.app
            .events
            .iter()
            .any(|e| e.text == "paste of 4000 characters ignored: type keys one at a time")
    );
}

#[test]
fn quitting_asks_only_when_armed() {
    let mut h = Harness::new();
    assert_eq!(h.press('q'), vec![Effect::Quit]);
    let mut h = Harness::new();
    h.press('a');
    h.press('y');
    h.run(1);
    assert!(h.press('q').is_empty());
    assert_eq!(h.app.mode, Mode::ConfirmQuit);
    assert!(h.key(KeyCode::Esc, KeyModifiers::NONE).is_empty());
    assert_eq!(h.app.mode, Mode::Normal);
    h.press('q');
    assert_eq!(h.press('y'), vec![Effect::Quit]);
    // Ctrl-C twice quits without an answer.
    let mut h = Harness::new();
    h.press('a');
    h.press('y');
    h.run(1);
    assert!(h.key(KeyCode::Char('c'), KeyModifiers::CONTROL).is_empty());
    assert_eq!(
        h.key(KeyCode::Char('c'), KeyModifiers::CONTROL),
        vec![Effect::Quit]
    );
}

#[test]
fn help_opens_and_closes() {
    let mut h = Harness::new();
    h.press('?');
    assert_eq!(h.app.mode, Mode::Help);
    assert!(
        h.key(KeyCode::Up, KeyModifiers::NONE).is_empty(),
        "keys are inert under help"
    );
    h.press('?');
    assert_eq!(h.app.mode, Mode::Normal);
    h.press('?');
    h.key(KeyCode::Esc, KeyModifiers::NONE);
    assert_eq!(h.app.mode, Mode::Normal);
}

#[test]
fn feasibility_warnings_show_a_servo_pushed_past_its_speed() {
    let mut h = Harness::new();
    h.press('a');
    h.press('y');
    for _ in 0..8 {
        h.key(KeyCode::PageUp, KeyModifiers::NONE);
    }
    for _ in 0..5 {
        h.press('}');
    }
    h.run(400);
    let w = h.app.warnings();
    assert!(w.iter().any(|w| w.contains("servo max")), "{w:?}");
}

/// An armed fish four seconds into swimming, for the snapshots.
fn swimming() -> Harness {
    let mut h = Harness::new();
    h.press('a');
    h.press('y');
    h.key(KeyCode::Up, KeyModifiers::NONE);
    h.run(200);
    h
}

#[test]
fn main_screen_120x40() {
    insta::assert_snapshot!(swimming().screen(120, 40));
}

#[test]
fn main_screen_80x24() {
    insta::assert_snapshot!(swimming().screen(80, 24));
}

#[test]
fn help_overlay_120x40() {
    let mut h = swimming();
    h.press('?');
    insta::assert_snapshot!(h.screen(120, 40));
}

#[test]
fn help_overlay_80x24() {
    let mut h = swimming();
    h.press('?');
    insta::assert_snapshot!(h.screen(80, 24));
}

#[test]
fn a_terminal_too_small_gets_a_message() {
    let screen = swimming().screen(60, 20);
    assert!(screen.contains("needs at least 80x24"), "{screen}");
}

#[test]
fn below_80x24_the_status_bar_keeps_the_safety_state_on_top() {
    let mut h = swimming();
    let top = |h: &Harness, w: u16, height: u16| {
        h.screen(w, height)
            .lines()
            .next()
            .unwrap_or_default()
            .to_string()
    };
    for (w, height) in [(60, 20), (40, 10), (20, 8), (10, 2)] {
        let line = top(&h, w, height);
        assert!(line.contains("ARMED"), "{w}x{height}: {line}");
    }
    h.press(' ');
    h.run(1);
    for (w, height) in [(60, 20), (20, 8), (10, 1)] {
        let line = top(&h, w, height);
        assert!(line.contains("E-STOP"), "{w}x{height}: {line}");
    }
}

#[test]
fn profile_keys_start_pause_and_stop_a_loaded_profile() {
    let f = robofish::config::FishFile::prototype();
    let profile = robofish::config::profile::Profile::load(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("profiles/turn.toml"),
        &f.fish,
        &f.limits,
    )
    .unwrap();
    let mut h = Harness::new();
    // Nothing loaded: p says so.
    assert!(h.press('p').is_empty());
    assert!(
        h.app
            .events
            .back()
            .unwrap()
            .text
            .contains("no profile to play")
    );
    h.app.pending_profile = Some((profile, 1.0, false));
    // Loaded but disarmed: it waits for arming.
    assert!(h.press('p').is_empty());
    assert!(h.app.events.back().unwrap().text.contains("arm first"));
    // Arming starts it.
    h.press('a');
    let effects = h.press('y');
    assert!(matches!(
        sent(&effects).as_slice(),
        [OperatorCommand::Arm, OperatorCommand::Play { .. }]
    ));
    h.run(25);
    let status = h.app.latest.as_ref().unwrap().playback.clone().unwrap();
    assert_eq!(status.name, "turn");
    assert!(status.elapsed_s > 0.4 && !status.paused);
    assert_eq!(sent(&h.press('p')), vec![OperatorCommand::PauseResume]);
    h.run(1);
    assert!(
        h.app
            .latest
            .as_ref()
            .unwrap()
            .playback
            .as_ref()
            .unwrap()
            .paused
    );
    assert_eq!(sent(&h.press('x')), vec![OperatorCommand::StopPlayback]);
    h.run(1);
    assert!(h.app.latest.as_ref().unwrap().playback.is_none());
    assert!(
        h.app
            .events
            .iter()
            .any(|e| e.text.contains("profile 'turn' stopped"))
    );
}

#[test]
fn a_parameter_key_takes_over_from_a_profile() {
    let f = robofish::config::FishFile::prototype();
    let profile = robofish::config::profile::Profile::load(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("profiles/cruise.toml"),
        &f.fish,
        &f.limits,
    )
    .unwrap();
    let mut h = Harness::new();
    h.app.pending_profile = Some((profile, 1.0, false));
    h.press('a');
    h.press('y');
    h.run(10);
    h.key(KeyCode::Up, KeyModifiers::NONE);
    h.run(1);
    assert!(h.app.latest.as_ref().unwrap().playback.is_none());
    assert!(h.app.events.iter().any(|e| {
        e.text
            .starts_with("operator took over from profile 'cruise'")
    }));
    assert!((h.stepper.controller().target().frequency_hz - 1.05).abs() < 1e-9);
}

#[test]
fn calibration_jogs_one_servo_at_a_time_and_writes_what_was_marked() {
    let mut h = Harness::new();
    // Disarmed, the servos cannot move: calibration asks to arm first.
    assert!(h.press('C').is_empty());
    assert!(h.app.events.back().unwrap().text.contains("arm first"));
    h.press('a');
    h.press('y');
    h.run(1);
    assert_eq!(
        sent(&h.press('C')),
        vec![OperatorCommand::Jog(Some([1500.0, 1500.0]))]
    );
    assert!(matches!(h.app.mode, Mode::Calibrate(_)), "{:?}", h.app.mode);
    for _ in 0..3 {
        h.key(KeyCode::Up, KeyModifiers::NONE);
    }
    assert_eq!(
        sent(&h.key(KeyCode::Right, KeyModifiers::NONE)),
        vec![OperatorCommand::Jog(Some([1531.0, 1500.0]))]
    );
    h.press('c');
    h.key(KeyCode::Tab, KeyModifiers::NONE);
    h.key(KeyCode::PageDown, KeyModifiers::NONE);
    h.press('[');
    for _ in 0..20 {
        h.key(KeyCode::PageUp, KeyModifiers::NONE);
    }
    h.press(']');
    let written = h.press('w');
    match written.as_slice() {
        [Effect::WriteCalibration(c)] => {
            assert_eq!(c[0].center_us, 1531.0);
            assert_eq!((c[1].min_us, c[1].max_us), (1450.0, 2450.0));
            assert_eq!(c[1].center_us, 1500.0);
        }
        other => panic!("{other:?}"),
    }
    // The parameter keys are not live while calibrating; Space still stops.
    h.run(1);
    assert_eq!(sent(&h.press(' ')), vec![OperatorCommand::EStop]);
    assert_eq!(h.app.mode, Mode::Normal);
}

#[test]
fn a_profile_recorded_in_the_session_plays_back_with_p() {
    let mut h = Harness::new();
    h.press('a');
    h.press('y');
    h.run(5);
    h.press('r');
    h.run(5);
    h.key(KeyCode::Up, KeyModifiers::NONE);
    h.run(5);
    let profile = h.saved_profile_on('r');
    assert_eq!(profile.keyframes.len(), 2);
    let effects = h.press('p');
    assert!(
        matches!(sent(&effects).as_slice(), [OperatorCommand::Play { profile: p, .. }] if **p == profile)
    );
}

/// A key label as written in the README (backticks, spacing) or in the key map.
fn normalised_keys(label: &str) -> String {
    label
        .replace('`', "")
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}

#[test]
fn the_readme_key_table_is_the_key_map() {
    let readme = include_str!("../README.md");
    let table: Vec<String> = readme
        .lines()
        .skip_while(|l| !l.starts_with("| keys | what they do |"))
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|l| normalised_keys(l.split('|').nth(1).unwrap()))
        .collect();
    let map: Vec<String> = robofish::tui::keys::help_rows()
        .into_iter()
        .map(|(k, _)| normalised_keys(k))
        .collect();
    assert_eq!(table, map, "the README's key table and the key map differ");
    // And each step the README states is the key map's.
    for (keys, help) in robofish::tui::keys::help_rows() {
        if help.contains("+/-") || help.starts_with("steer left") {
            let row = readme
                .lines()
                .find(|l| {
                    l.starts_with('|')
                        && normalised_keys(l.split('|').nth(1).unwrap()) == normalised_keys(keys)
                })
                .unwrap();
            assert!(
                row.contains(&help),
                "README row {row:?} does not say {help:?}"
            );
        }
    }
}

#[test]
fn every_key_of_the_map_reaches_its_action() {
    use robofish::tui::keys::{BINDINGS, Scope};
    for b in BINDINGS {
        let calibration = robofish::config::FishFile::prototype().calibration;
        let mode = match b.scope {
            Scope::Always | Scope::Normal => Mode::Normal,
            Scope::Confirm => Mode::ConfirmArm,
            Scope::Calibrate => Mode::Calibrate(robofish::tui::app::CalibrationSession {
                joint: 0,
                pulses_us: [1500.0; 2],
                values: calibration,
            }),
            Scope::Prompt => Mode::TypeHeading(String::new()),
        };
        for (key, action) in b.keys {
            let mut modifiers = KeyModifiers::NONE;
            if key.shift {
                modifiers |= KeyModifiers::SHIFT;
            }
            if key.ctrl {
                modifiers |= KeyModifiers::CONTROL;
            }
            let event = crossterm::event::KeyEvent::new(key.code, modifiers);
            assert_eq!(
                robofish::tui::keys::action_for(&mode, event),
                Some(*action),
                "{} in {:?}",
                b.label,
                b.scope
            );
        }
    }
}

/// The swimming fish as the status bar would show it at the tank or on the simulator, with a
/// long recording path and its size.
fn status_case(tank: bool) -> Harness {
    let mut h = swimming();
    h.app.recording = Some(std::path::PathBuf::from(
        "/home/operator/experiments/tank-trials/2026-12-14/logs/20261214-161510-tank.rrd",
    ));
    h.app.recording_bytes = Some(319_500);
    if tank {
        h.app.backend = "tank".into();
        let mut s = h.app.latest.clone().unwrap();
        s.telemetry.physics = None;
        s.telemetry.link = Some(robofish::tank::link::LinkHealth {
            state: robofish::tank::link::LinkState::Ok,
            rtt_ms: Some(6.3),
            host_rx_errors: 0,
            board_rx_errors: 2,
            unacknowledged: 1,
            board_armed: true,
            board_estop: false,
            reconnects: 0,
        });
        let _ = h.app.on_snapshot(s);
    }
    h
}

#[test]
fn the_status_bar_keeps_safety_and_link_in_sight_at_every_size() {
    for tank in [true, false] {
        let h = status_case(tank);
        let mut bars = String::new();
        for (w, hgt) in [(120, 40), (100, 30), (80, 24)] {
            let screen = h.screen(w, hgt);
            let bar = screen.lines().next().unwrap().to_string();
            assert!(bar.contains("ARMED"), "{w}x{hgt}: {bar}");
            if tank {
                assert!(bar.contains("link OK"), "{w}x{hgt}: {bar}");
                assert!(bar.contains("6.3 ms"), "{w}x{hgt}: {bar}");
            }
            bars.push_str(&format!("{w}x{hgt}: {bar}\n"));
        }
        let name = if tank {
            "status_bar_tank"
        } else {
            "status_bar_sim"
        };
        insta::assert_snapshot!(name, bars);
    }
}
