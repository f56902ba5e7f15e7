//! The key map: terminal keys to actions. Shown in the help overlay and the README.

use super::app::{Action, JOG_COARSE_US, JOG_FINE_US, JOG_US, Mode, steps};
use crate::control::Param;
use crossterm::event::{KeyCode, KeyEvent, KeyEventKind, KeyModifiers};

/// `(keys, what they do)` for the help overlay, in the order shown.
pub const HELP: &[(&str, &str)] = &[
    (
        "Space",
        "E-STOP: amplitude 0, joints neutral, disarm (always)",
    ),
    ("a  then y", "arm (asks to confirm)"),
    ("d", "disarm: joints ramp to neutral"),
    ("Up / Down", "tail-beat frequency +/- 0.05 Hz"),
    ("PgUp / PgDn", "tail-beat frequency +/- 0.25 Hz"),
    ("] / [", "tail amplitude +/- 0.005 BL"),
    ("} / {", "tail amplitude +/- 0.02 BL"),
    (". / ,", "wavelength +/- 0.05 m"),
    ("> / <", "wavelength +/- 0.25 m"),
    ("E / e", "envelope ratio c2/c1 +/- 0.02"),
    ("Left / Right", "steer left / right 1 deg"),
    ("Shift+Left/Right", "steer left / right 5 deg"),
    ("c", "steering back to centre"),
    ("g", "switch gait Lighthill / sinusoid (via zero amplitude)"),
    ("h", "switch hydro model (simulator)"),
    ("1 - 9", "parameter presets from the fish file"),
    ("p", "play the loaded profile / pause / resume"),
    ("x", "stop the profile (parameter keys also take over)"),
    ("r", "record a profile of your changes / stop and save it"),
    (
        "C",
        "calibrate the servos (armed, at the tank); keys shown there",
    ),
    ("?", "this help"),
    ("q  or  Ctrl-C", "quit (asks to confirm when armed)"),
];

/// Whether a key is the E-STOP, which means the same in every mode.
pub fn is_estop_key(key: &KeyEvent) -> bool {
    key.kind != KeyEventKind::Release && key.code == KeyCode::Char(' ')
}

/// The action for a key in a mode, if any.
pub fn action_for(mode: Mode, key: KeyEvent) -> Option<Action> {
    if key.kind == KeyEventKind::Release {
        return None;
    }
    let ctrl = key.modifiers.contains(KeyModifiers::CONTROL);
    let shift = key.modifiers.contains(KeyModifiers::SHIFT);
    // These work in every mode.
    match key.code {
        KeyCode::Char(' ') => return Some(Action::EStop),
        KeyCode::Char('c') if ctrl => return Some(Action::RequestQuit),
        _ => {}
    }
    if matches!(mode, Mode::ConfirmArm | Mode::ConfirmQuit) {
        return match key.code {
            KeyCode::Char('y') | KeyCode::Char('Y') | KeyCode::Enter => Some(Action::Confirm),
            KeyCode::Char('n') | KeyCode::Char('N') | KeyCode::Esc => Some(Action::Cancel),
            _ => None,
        };
    }
    if mode == Mode::Calibrate {
        return match key.code {
            KeyCode::Tab => Some(Action::NextJoint),
            KeyCode::Up => Some(Action::Jog(JOG_US)),
            KeyCode::Down => Some(Action::Jog(-JOG_US)),
            KeyCode::PageUp => Some(Action::Jog(JOG_COARSE_US)),
            KeyCode::PageDown => Some(Action::Jog(-JOG_COARSE_US)),
            KeyCode::Right => Some(Action::Jog(JOG_FINE_US)),
            KeyCode::Left => Some(Action::Jog(-JOG_FINE_US)),
            KeyCode::Char('c') => Some(Action::MarkCentre),
            KeyCode::Char('[') => Some(Action::MarkMin),
            KeyCode::Char(']') => Some(Action::MarkMax),
            KeyCode::Char('w') => Some(Action::WriteCalibration),
            KeyCode::Char('C') | KeyCode::Esc => Some(Action::ToggleCalibration),
            KeyCode::Char('q') => Some(Action::RequestQuit),
            _ => None,
        };
    }
    let fine = |p: Param, sign: f64| Some(Action::Adjust(p, sign * steps(p).0));
    let coarse = |p: Param, sign: f64| Some(Action::Adjust(p, sign * steps(p).1));
    match key.code {
        KeyCode::Esc => Some(Action::Cancel),
        KeyCode::Char('?') => Some(Action::ToggleHelp),
        KeyCode::Char('q') => Some(Action::RequestQuit),
        KeyCode::Up => fine(Param::Frequency, 1.0),
        KeyCode::Down => fine(Param::Frequency, -1.0),
        KeyCode::PageUp => coarse(Param::Frequency, 1.0),
        KeyCode::PageDown => coarse(Param::Frequency, -1.0),
        KeyCode::Char(']') => fine(Param::Amplitude, 1.0),
        KeyCode::Char('[') => fine(Param::Amplitude, -1.0),
        KeyCode::Char('}') => coarse(Param::Amplitude, 1.0),
        KeyCode::Char('{') => coarse(Param::Amplitude, -1.0),
        KeyCode::Char('.') => fine(Param::Wavelength, 1.0),
        KeyCode::Char(',') => fine(Param::Wavelength, -1.0),
        KeyCode::Char('>') => coarse(Param::Wavelength, 1.0),
        KeyCode::Char('<') => coarse(Param::Wavelength, -1.0),
        KeyCode::Char('E') => fine(Param::EnvelopeRatio, 1.0),
        KeyCode::Char('e') => fine(Param::EnvelopeRatio, -1.0),
        // Left turns left: a positive bias.
        KeyCode::Left if shift => coarse(Param::Steering, 1.0),
        KeyCode::Right if shift => coarse(Param::Steering, -1.0),
        KeyCode::Left => fine(Param::Steering, 1.0),
        KeyCode::Right => fine(Param::Steering, -1.0),
        KeyCode::Char('c') => Some(Action::CentreSteering),
        KeyCode::Char('g') => Some(Action::SwitchGait),
        KeyCode::Char('h') => Some(Action::ToggleHydro),
        KeyCode::Char('a') => Some(Action::RequestArm),
        KeyCode::Char('d') => Some(Action::Disarm),
        KeyCode::Char('p') => Some(Action::PlayPause),
        KeyCode::Char('x') => Some(Action::StopPlayback),
        KeyCode::Char('r') => Some(Action::ToggleProfileRecording),
        KeyCode::Char('C') => Some(Action::ToggleCalibration),
        KeyCode::Char(c @ '1'..='9') => Some(Action::Preset(c as usize - '1' as usize)),
        _ => None,
    }
}
