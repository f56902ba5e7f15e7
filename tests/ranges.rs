//! One range per parameter. Each place that holds a parameter to a range (the fish file's
//! default gait and presets, the command line's flags, gait profiles, the controller's targets
//! and presets) is probed from the outside: bisection finds the lowest and highest value it
//! accepts (or clamps to), and every one must find the parameter table's range, `Param::range`
//! within the fish file's limits (and `Param::model_range` for `--unlimited`).

mod common;

use clap::Parser as _;
use robofish::cli::{Cli, Command};
use robofish::config::FishFile;
use robofish::config::fish_file::PresetParams;
use robofish::config::profile::Profile;
use robofish::control::{Controller, OperatorCommand, Param};
use robofish::model::{GaitKind, HydroModel};
use robofish::sim::SwimSettings;
use std::path::Path;

const PROTOTYPE: &str = include_str!("../profiles/fish-74cm.toml");

/// The other gait parameters while one is probed: a wave the chord fit always follows (no
/// amplitude), or, to probe the amplitude, the longest wavelength the limits allow.
fn neutral(file: &FishFile, probed: Param) -> Vec<(Param, f64)> {
    let mut others = vec![];
    if probed != Param::Amplitude {
        others.push((Param::Amplitude, 0.0));
    } else {
        others.push((Param::Wavelength, file.limits.max_wavelength_m));
    }
    others
}

/// The lowest and highest values `accepts` takes, by bisection from a value inside the table's
/// range toward far outside it on both sides.
fn found_range(inside: f64, accepts: &dyn Fn(f64) -> bool) -> (f64, f64) {
    assert!(accepts(inside), "{inside} is refused");
    let edge = |outward: f64| {
        let far = inside + outward * 1e6;
        if accepts(far) {
            return far;
        }
        let (mut good, mut bad) = (inside, far);
        // From a million away to a billionth: 50 halvings, and a few more.
        for _ in 0..56 {
            let mid = 0.5 * (good + bad);
            if accepts(mid) {
                good = mid;
            } else {
                bad = mid;
            }
        }
        good
    };
    (edge(-1.0), edge(1.0))
}

fn fish_file_accepts(param: Param, value: f64) -> bool {
    let file = FishFile::prototype();
    let mut text = common::toml_with(PROTOTYPE, "gait", param.key(), &format!("{value:?}"));
    for (p, v) in neutral(&file, param) {
        text = common::toml_with(&text, "gait", p.key(), &format!("{v:?}"));
    }
    FishFile::parse(Path::new("fish.toml"), &text).is_ok()
}

fn preset_in_fish_file_accepts(param: Param, value: f64) -> bool {
    let file = FishFile::prototype();
    let mut preset = vec![
        ("frequency_hz", 1.0),
        ("tail_amplitude_bl", 0.0),
        ("wavelength_m", 1.0),
        ("envelope_ratio", 0.0868),
    ];
    let mut set = |key: &str, v: f64| {
        for (k, x) in &mut preset {
            if *k == key {
                *x = v;
            }
        }
    };
    for (p, v) in neutral(&file, param) {
        set(p.key(), v);
    }
    set(param.key(), value);
    let table: String = preset
        .iter()
        .map(|(k, v)| format!("{k} = {v:?}\n"))
        .collect();
    let text = format!("{PROTOTYPE}\n[[presets]]\nname = \"probe\"\n{table}");
    FishFile::parse(Path::new("fish.toml"), &text).is_ok()
}

fn flag(param: Param) -> &'static str {
    match param {
        Param::Frequency => "--tbf",
        Param::Amplitude => "--amplitude",
        Param::Wavelength => "--wavelength",
        Param::EnvelopeRatio => "--envelope-ratio",
        Param::Steering => "--steering",
    }
}

fn cli_accepts(param: Param, value: f64, unlimited: bool) -> bool {
    let file = FishFile::prototype();
    let mut args: Vec<String> = vec!["robofish".into(), "sim".into(), "--headless".into()];
    if unlimited {
        args.push("--unlimited".into());
    }
    for (p, v) in neutral(&file, param) {
        args.push(flag(p).into());
        args.push(format!("{v:?}"));
    }
    args.push(format!("{}={value:?}", flag(param)));
    let Ok(cli) = Cli::try_parse_from(&args) else {
        return false;
    };
    let Some(Command::Sim(sim)) = cli.command else {
        panic!("not sim")
    };
    sim.gait.settings(&file).is_ok()
}

fn profile_accepts(param: Param, value: f64) -> bool {
    let file = FishFile::prototype();
    let mut keys = format!("{} = {value:?}\n", param.key());
    for (p, v) in neutral(&file, param) {
        keys.push_str(&format!("{} = {v:?}\n", p.key()));
    }
    let text = format!("name = \"probe\"\n[[keyframe]]\ntime_s = 0\n{keys}");
    Profile::parse(Path::new("probe.toml"), &text, &file.fish, &file.limits).is_ok()
}

fn controller() -> (FishFile, Controller) {
    let file = FishFile::prototype();
    let start = SwimSettings::defaults(&file.fish);
    let c = Controller::new(file.fish.clone(), file.limits, start, HydroModel::Lighthill);
    (file, c)
}

/// What the controller's target becomes when `value` is asked for (it clamps).
fn controller_target(param: Param, value: f64) -> f64 {
    let (file, mut c) = controller();
    for (p, v) in neutral(&file, param) {
        c.apply(OperatorCommand::Set { param: p, value: v });
    }
    c.apply(OperatorCommand::Set { param, value });
    param.get(c.target())
}

/// What the controller's target becomes for a preset asking `value`.
fn preset_target(param: Param, value: f64) -> f64 {
    let (file, mut c) = controller();
    let mut s = SwimSettings::defaults(&file.fish);
    for (p, v) in neutral(&file, param) {
        p.set(&mut s, v);
    }
    param.set(&mut s, value);
    c.apply(OperatorCommand::Preset(PresetParams {
        name: "probe".into(),
        gait: s.gait_params(),
        kind: GaitKind::Lighthill,
    }));
    param.get(c.target())
}

fn assert_same(what: &str, param: Param, found: (f64, f64), table: (f64, f64)) {
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + b.abs());
    assert!(
        close(found.0, table.0) && close(found.1, table.1),
        "{what} holds {} to {found:?}, the table to {table:?}",
        param.name()
    );
}

#[test]
fn every_place_holds_each_parameter_to_the_one_table() {
    let file = FishFile::prototype();
    let gait_params = [
        Param::Frequency,
        Param::Amplitude,
        Param::Wavelength,
        Param::EnvelopeRatio,
    ];
    // The parameters probed side by side (each probe is independent).
    std::thread::scope(|scope| {
        for param in Param::ALL {
            let file = &file;
            scope.spawn(move || probe(file, param, &gait_params));
        }
    });
}

fn probe(file: &FishFile, param: Param, gait_params: &[Param]) {
    let table = param.range(&file.limits);
    let inside = 0.5 * (table.0 + table.1);
    if gait_params.contains(&param) {
        let found = found_range(inside, &|v| fish_file_accepts(param, v));
        assert_same("the fish file's [gait]", param, found, table);
        let found = found_range(inside, &|v| preset_in_fish_file_accepts(param, v));
        assert_same("the fish file's [[presets]]", param, found, table);
        let found = (preset_target(param, -1e9), preset_target(param, 1e9));
        assert_same("the controller's presets", param, found, table);
    }
    let found = found_range(inside, &|v| cli_accepts(param, v, false));
    assert_same("the command line", param, found, table);
    let found = found_range(inside, &|v| profile_accepts(param, v));
    assert_same("a profile's keyframes", param, found, table);
    let found = (
        controller_target(param, -1e9),
        controller_target(param, 1e9),
    );
    assert_same("the controller's targets", param, found, table);
    // Beyond the limits, --unlimited holds to what the model swims.
    let model = param.model_range(&file.fish);
    let found = found_range(inside, &|v| cli_accepts(param, v, true));
    assert_same("the command line with --unlimited", param, found, model);
}
