//! The key map, as data: one table of bindings (where a key works, what it does, how it is
//! written) from which the key handling, the help overlay, the footer and the calibration hints
//! are all made, and against which a test checks the README's key table.

use super::app::{Action, JOG_COARSE_US, JOG_FINE_US, JOG_US, Mode};
use crate::control::Param;
use crossterm::event::{KeyCode, KeyEvent, KeyEventKind, KeyModifiers};

/// Where a binding works.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scope {
    /// In every mode, before anything else.
    Always,
    /// The main screen (and the help overlay, which closes on its own keys).
    Normal,
    /// A yes/no question (arm, quit).
    Confirm,
    /// Jogging the servos to calibrate them.
    Calibrate,
    /// Typing a number (the heading to hold): characters are typed, not looked up.
    Prompt,
}

impl Scope {
    fn of(mode: &Mode) -> Self {
        match mode {
            Mode::Normal | Mode::Help => Scope::Normal,
            Mode::ConfirmArm | Mode::ConfirmQuit => Scope::Confirm,
            Mode::Calibrate(_) => Scope::Calibrate,
            Mode::TypeHeading(_) => Scope::Prompt,
        }
    }
}

/// One key: a character is matched whatever Shift says (the terminal has already applied it);
/// another key (an arrow) is matched with or without Shift as given. Control must match.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Key {
    pub code: KeyCode,
    pub shift: bool,
    pub ctrl: bool,
}

const fn ch(c: char) -> Key {
    Key {
        code: KeyCode::Char(c),
        shift: false,
        ctrl: false,
    }
}

const fn key(code: KeyCode) -> Key {
    Key {
        code,
        shift: false,
        ctrl: false,
    }
}

const fn shifted(code: KeyCode) -> Key {
    Key {
        code,
        shift: true,
        ctrl: false,
    }
}

const fn ctrl(c: char) -> Key {
    Key {
        code: KeyCode::Char(c),
        shift: false,
        ctrl: true,
    }
}

impl Key {
    fn matches(&self, event: &KeyEvent) -> bool {
        let ctrl = event.modifiers.contains(KeyModifiers::CONTROL);
        let shift = event.modifiers.contains(KeyModifiers::SHIFT);
        self.code == event.code
            && self.ctrl == ctrl
            && (matches!(self.code, KeyCode::Char(_)) || self.shift == shift)
    }
}

/// What the help overlay says a binding does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Help {
    Text(&'static str),
    /// `<parameter> +/- <fine or coarse step> <unit>`, from the parameter table.
    Step(Param, Coarseness),
    /// `steer left / right <step> deg`.
    Steer(Coarseness),
    /// Not listed on its own (another row names it).
    Hidden,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Coarseness {
    Fine,
    Coarse,
}

/// A row of the key map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Binding {
    pub scope: Scope,
    /// Each key and its action.
    pub keys: &'static [(Key, Action)],
    /// How the keys are written in the help overlay and the README.
    pub label: &'static str,
    pub help: Help,
    /// `(keys, word)` in the footer (main screen) or the hints (calibration).
    pub hint: Option<(&'static str, &'static str)>,
}

const fn step(p: Param, c: Coarseness, sign: f64) -> Action {
    let (fine, coarse) = p.steps();
    Action::Adjust(
        p,
        sign * match c {
            Coarseness::Fine => fine,
            Coarseness::Coarse => coarse,
        },
    )
}

use Coarseness::{Coarse, Fine};
use Scope::{Always, Calibrate, Confirm, Normal, Prompt};

const fn row(
    scope: Scope,
    keys: &'static [(Key, Action)],
    label: &'static str,
    help: Help,
    hint: Option<(&'static str, &'static str)>,
) -> Binding {
    Binding {
        scope,
        keys,
        label,
        help,
        hint,
    }
}

/// The whole key map, in the order the help shows it.
pub const BINDINGS: &[Binding] = &[
    row(
        Always,
        &[(ch(' '), Action::EStop)],
        "Space",
        Help::Text("E-STOP: amplitude 0, joints neutral, disarm (always)"),
        Some(("Space", "E-STOP")),
    ),
    row(
        Always,
        &[(ctrl('c'), Action::RequestQuit)],
        "Ctrl-C",
        Help::Hidden,
        None,
    ),
    row(
        Normal,
        &[(ch('a'), Action::RequestArm)],
        "a  then y",
        Help::Text("arm (asks to confirm)"),
        Some(("a", "arm")),
    ),
    row(
        Normal,
        &[(ch('d'), Action::Disarm)],
        "d",
        Help::Text("disarm: joints ramp to neutral"),
        None,
    ),
    row(
        Normal,
        &[
            (key(KeyCode::Up), step(Param::Frequency, Fine, 1.0)),
            (key(KeyCode::Down), step(Param::Frequency, Fine, -1.0)),
        ],
        "Up / Down",
        Help::Step(Param::Frequency, Fine),
        Some(("Up/Down", "TBF")),
    ),
    row(
        Normal,
        &[
            (key(KeyCode::PageUp), step(Param::Frequency, Coarse, 1.0)),
            (key(KeyCode::PageDown), step(Param::Frequency, Coarse, -1.0)),
        ],
        "PgUp / PgDn",
        Help::Step(Param::Frequency, Coarse),
        None,
    ),
    row(
        Normal,
        &[
            (ch(']'), step(Param::Amplitude, Fine, 1.0)),
            (ch('['), step(Param::Amplitude, Fine, -1.0)),
        ],
        "] / [",
        Help::Step(Param::Amplitude, Fine),
        Some(("[ ]", "amplitude")),
    ),
    row(
        Normal,
        &[
            (ch('}'), step(Param::Amplitude, Coarse, 1.0)),
            (ch('{'), step(Param::Amplitude, Coarse, -1.0)),
        ],
        "} / {",
        Help::Step(Param::Amplitude, Coarse),
        None,
    ),
    row(
        Normal,
        &[
            (ch('.'), step(Param::Wavelength, Fine, 1.0)),
            (ch(','), step(Param::Wavelength, Fine, -1.0)),
        ],
        ". / ,",
        Help::Step(Param::Wavelength, Fine),
        Some((", .", "wavelength")),
    ),
    row(
        Normal,
        &[
            (ch('>'), step(Param::Wavelength, Coarse, 1.0)),
            (ch('<'), step(Param::Wavelength, Coarse, -1.0)),
        ],
        "> / <",
        Help::Step(Param::Wavelength, Coarse),
        None,
    ),
    row(
        Normal,
        &[
            (ch('E'), step(Param::EnvelopeRatio, Fine, 1.0)),
            (ch('e'), step(Param::EnvelopeRatio, Fine, -1.0)),
        ],
        "E / e",
        Help::Step(Param::EnvelopeRatio, Fine),
        None,
    ),
    // Left turns left: a positive bias.
    row(
        Normal,
        &[
            (key(KeyCode::Left), step(Param::Steering, Fine, 1.0)),
            (key(KeyCode::Right), step(Param::Steering, Fine, -1.0)),
        ],
        "Left / Right",
        Help::Steer(Fine),
        Some(("Left/Right", "steer")),
    ),
    row(
        Normal,
        &[
            (shifted(KeyCode::Left), step(Param::Steering, Coarse, 1.0)),
            (shifted(KeyCode::Right), step(Param::Steering, Coarse, -1.0)),
        ],
        "Shift+Left/Right",
        Help::Steer(Coarse),
        None,
    ),
    row(
        Normal,
        &[(ch('c'), Action::CentreSteering)],
        "c",
        Help::Text("steering back to centre"),
        None,
    ),
    row(
        Normal,
        &[(ch('g'), Action::SwitchGait)],
        "g",
        Help::Text("switch gait Lighthill / sinusoid (via zero amplitude)"),
        None,
    ),
    row(
        Normal,
        &[(ch('h'), Action::ToggleHydro)],
        "h",
        Help::Text("switch hydro model (simulator)"),
        None,
    ),
    row(
        Normal,
        &[
            (ch('H'), Action::HoldHeading),
            (ch('T'), Action::TypeHeading),
            (ch('G'), Action::GoToGoal),
        ],
        "H / T / G",
        Help::Text("camera loop: hold heading / type one / swim the route"),
        None,
    ),
    row(
        Normal,
        &[
            (ch('1'), Action::Preset(0)),
            (ch('2'), Action::Preset(1)),
            (ch('3'), Action::Preset(2)),
            (ch('4'), Action::Preset(3)),
            (ch('5'), Action::Preset(4)),
            (ch('6'), Action::Preset(5)),
            (ch('7'), Action::Preset(6)),
            (ch('8'), Action::Preset(7)),
            (ch('9'), Action::Preset(8)),
        ],
        "1 - 9",
        Help::Text("parameter presets from the fish file"),
        None,
    ),
    row(
        Normal,
        &[
            (ch('p'), Action::PlayPause),
            (ch('x'), Action::StopPlayback),
        ],
        "p / x",
        Help::Text("play the loaded profile, pause, resume / stop it"),
        None,
    ),
    row(
        Normal,
        &[(ch('r'), Action::ToggleProfileRecording)],
        "r",
        Help::Text("record a profile of your changes / stop and save it"),
        None,
    ),
    row(
        Normal,
        &[(ch('C'), Action::ToggleCalibration)],
        "C",
        Help::Text("calibrate the servos (armed, at the tank); keys shown there"),
        None,
    ),
    row(
        Normal,
        &[(ch('?'), Action::ToggleHelp)],
        "?",
        Help::Text("this help"),
        Some(("?", "help")),
    ),
    row(
        Normal,
        &[(ch('q'), Action::RequestQuit)],
        "q  or  Ctrl-C",
        Help::Text("quit (asks to confirm when armed)"),
        Some(("q", "quit")),
    ),
    row(
        Normal,
        &[(key(KeyCode::Esc), Action::Cancel)],
        "Esc",
        Help::Hidden,
        None,
    ),
    row(
        Confirm,
        &[
            (ch('y'), Action::Confirm),
            (ch('Y'), Action::Confirm),
            (key(KeyCode::Enter), Action::Confirm),
        ],
        "y",
        Help::Hidden,
        None,
    ),
    row(
        Confirm,
        &[
            (ch('n'), Action::Cancel),
            (ch('N'), Action::Cancel),
            (key(KeyCode::Esc), Action::Cancel),
        ],
        "n",
        Help::Hidden,
        None,
    ),
    row(
        Prompt,
        &[(key(KeyCode::Enter), Action::Confirm)],
        "Enter",
        Help::Hidden,
        Some(("Enter", "hold it")),
    ),
    row(
        Prompt,
        &[(key(KeyCode::Esc), Action::Cancel)],
        "Esc",
        Help::Hidden,
        Some(("Esc", "cancel")),
    ),
    row(
        Prompt,
        &[(key(KeyCode::Backspace), Action::DeleteChar)],
        "Backspace",
        Help::Hidden,
        None,
    ),
    row(
        Calibrate,
        &[(key(KeyCode::Tab), Action::NextJoint)],
        "Tab",
        Help::Hidden,
        Some(("Tab", "joint")),
    ),
    row(
        Calibrate,
        &[
            (key(KeyCode::Up), Action::Jog(JOG_US)),
            (key(KeyCode::Down), Action::Jog(-JOG_US)),
        ],
        "Up / Down",
        Help::Hidden,
        Some(("Up/Down", "+-10 us")),
    ),
    row(
        Calibrate,
        &[
            (key(KeyCode::PageUp), Action::Jog(JOG_COARSE_US)),
            (key(KeyCode::PageDown), Action::Jog(-JOG_COARSE_US)),
        ],
        "PgUp / PgDn",
        Help::Hidden,
        Some(("PgUp/PgDn", "+-50")),
    ),
    row(
        Calibrate,
        &[
            (key(KeyCode::Right), Action::Jog(JOG_FINE_US)),
            (key(KeyCode::Left), Action::Jog(-JOG_FINE_US)),
        ],
        "Left / Right",
        Help::Hidden,
        Some(("Left/Right", "+-1")),
    ),
    row(
        Calibrate,
        &[(ch('c'), Action::MarkCentre)],
        "c",
        Help::Hidden,
        Some(("c", "mark centre")),
    ),
    row(
        Calibrate,
        &[(ch('['), Action::MarkMin)],
        "[",
        Help::Hidden,
        Some(("[", "mark min")),
    ),
    row(
        Calibrate,
        &[(ch(']'), Action::MarkMax)],
        "]",
        Help::Hidden,
        Some(("]", "mark max")),
    ),
    row(
        Calibrate,
        &[(ch('w'), Action::WriteCalibration)],
        "w",
        Help::Hidden,
        Some(("w", "write to the fish file")),
    ),
    row(
        Calibrate,
        &[
            (ch('C'), Action::ToggleCalibration),
            (key(KeyCode::Esc), Action::ToggleCalibration),
        ],
        "Esc or C",
        Help::Hidden,
        Some(("Esc or C", "done")),
    ),
    row(
        Calibrate,
        &[(ch('q'), Action::RequestQuit)],
        "q",
        Help::Hidden,
        None,
    ),
];

/// Whether a key is the E-STOP, which means the same in every mode.
pub fn is_estop_key(key: &KeyEvent) -> bool {
    key.kind != KeyEventKind::Release && key.code == KeyCode::Char(' ')
}

/// The action for a key in a mode, if any: the `Always` bindings first, then the mode's.
pub fn action_for(mode: &Mode, event: KeyEvent) -> Option<Action> {
    if event.kind == KeyEventKind::Release {
        return None;
    }
    let scope = Scope::of(mode);
    let bound = [Always, scope].into_iter().find_map(|s| {
        BINDINGS
            .iter()
            .filter(|b| b.scope == s)
            .flat_map(|b| b.keys.iter())
            .find(|(k, _)| k.matches(&event))
            .map(|(_, a)| *a)
    });
    match (bound, scope, event.code) {
        (None, Scope::Prompt, KeyCode::Char(c))
            if !event.modifiers.contains(KeyModifiers::CONTROL) =>
        {
            Some(Action::TypeChar(c))
        }
        _ => bound,
    }
}

/// A step as written in the help (`0.05`, `1`).
fn step_text(p: Param, c: Coarseness) -> String {
    let (fine, coarse) = p.steps();
    format!("{}", if c == Fine { fine } else { coarse })
}

impl Help {
    pub fn text(&self) -> Option<String> {
        match *self {
            Help::Text(t) => Some(t.to_string()),
            Help::Step(p, c) => Some(
                format!("{} +/- {} {}", p.long_name(), step_text(p, c), p.unit())
                    .trim_end()
                    .to_string(),
            ),
            Help::Steer(c) => Some(format!(
                "steer left / right {} {}",
                step_text(Param::Steering, c),
                Param::Steering.unit()
            )),
            Help::Hidden => None,
        }
    }
}

/// `(keys, what they do)` for the help overlay, in the order shown.
pub fn help_rows() -> Vec<(&'static str, String)> {
    BINDINGS
        .iter()
        .filter_map(|b| b.help.text().map(|t| (b.label, t)))
        .collect()
}

/// `(keys, word)` hints of a scope, in table order (the footer: `Normal` and `Always`).
pub fn hints(scopes: &[Scope]) -> Vec<(&'static str, &'static str)> {
    BINDINGS
        .iter()
        .filter(|b| scopes.contains(&b.scope))
        .filter_map(|b| b.hint)
        .collect()
}
