//! Helpers shared by the integration tests.
#![allow(dead_code)]

pub mod board_process;
pub mod boards;
pub mod camera_rig;
pub mod cpu_load;
pub mod filmed_run;
pub mod harness;
pub mod independent_fish;
pub mod rig_video;
pub mod tmux;

use robofish::model::{Fish, FishModel, HydroModel, ServoModel, StepInputs};
use robofish::sim::{Simulation, StepSample, SwimSettings};

/// A simulation of `fish` at its default gait.
pub fn simulation(fish: Fish, hydro: HydroModel, servo: ServoModel, dt_s: f64) -> Simulation {
    let settings = SwimSettings::defaults(&fish);
    Simulation::new(FishModel::new(fish, hydro, servo), settings.shape(), dt_s).unwrap()
}

/// `f` of each of `items`, one thread each (runs of the model are independent and CPU-bound).
pub fn in_parallel<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    std::thread::scope(|scope| {
        let f = &f;
        let handles: Vec<_> = items.iter().map(|x| scope.spawn(move || f(x))).collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    })
}

/// The fish's default gait with another TBF (Hz), tail amplitude (BL) and wavelength (m).
pub fn gait_at(
    fish: &Fish,
    frequency_hz: f64,
    amplitude_bl: f64,
    wavelength_m: f64,
) -> SwimSettings {
    SwimSettings {
        frequency_hz,
        tail_amplitude_bl: amplitude_bl,
        wavelength_m,
        ..SwimSettings::defaults(fish)
    }
}

pub fn inputs(frequency_hz: f64, bias_command_rad: f64) -> StepInputs {
    StepInputs::gait(frequency_hz, bias_command_rad)
}

/// Runs `steps` steps and returns every sample, plus the closing one.
pub fn samples(sim: &mut Simulation, inputs: &StepInputs, steps: usize) -> Vec<StepSample> {
    let mut out: Vec<StepSample> = (0..steps).map(|_| sim.step(inputs)).collect();
    out.push(sim.observe(inputs));
    out
}

/// The prototype in a vacuum: no fluid, so no added mass and no external force.
pub fn vacuum_fish() -> Fish {
    let mut f = Fish::prototype();
    f.fluid.density_kg_m3 = 0.0;
    f
}

/// The prototype in an ideal fluid: added mass, but no drag.
pub fn ideal_fluid_fish() -> Fish {
    let mut f = Fish::prototype();
    f.fluid.tangential_drag = 0.0;
    f.fluid.normal_drag = 0.0;
    f
}

/// The `robofish` binary run in `dir`, with no input.
pub fn robofish_in(dir: &std::path::Path, args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_robofish"))
        .current_dir(dir)
        .args(args)
        .stdin(std::process::Stdio::null())
        .output()
        .expect("run robofish")
}

/// The `robofish` binary with no input, run in the system's temporary directory (so that a
/// default output never lands in the repository).
pub fn robofish(args: &[&str]) -> std::process::Output {
    robofish_in(&std::env::temp_dir(), args)
}

/// Standard error alone.
pub fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A refusal as the command line gives one: exit status 2, `message` on standard error, and no
/// panic. `what` names the case in the failure.
pub fn refused(o: &std::process::Output, what: &str, message: &str) {
    let e = stderr(o);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{what}: exit {:?}: {}",
        o.status,
        output_text(o)
    );
    assert!(e.contains(message), "{what}: no '{message}' in: {e}");
    assert!(!e.contains("panicked"), "{what}: {e}");
}

/// `ffmpeg` with `args` (quiet, overwriting its output), checked to succeed.
pub fn ffmpeg(args: &[&str]) {
    let o = std::process::Command::new("ffmpeg")
        .args(["-hide_banner", "-loglevel", "error", "-y"])
        .args(args)
        .output()
        .expect("ffmpeg runs (.ci/test-deps installs it)");
    assert!(
        o.status.success(),
        "ffmpeg {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Standard output and error together.
pub fn output_text(o: &std::process::Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// A fresh, empty directory for one test.
pub fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("robofish-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A TOML text with `key` in `[table]` (the first such line) set to `value`.
pub fn toml_with(text: &str, table: &str, key: &str, value: &str) -> String {
    let mut out = vec![];
    let mut current = String::new();
    let mut done = false;
    for line in text.lines() {
        let t = line.trim();
        if t.starts_with('[') {
            current = t.trim_matches(|c| c == '[' || c == ']').to_string();
        }
        if !done && current == table && t.split('=').next().map(str::trim) == Some(key) {
            out.push(format!("{key} = {value}"));
            done = true;
        } else {
            out.push(line.to_string());
        }
    }
    assert!(done, "no {table}.{key} in the text");
    out.join("\n") + "\n"
}

/// Waits until `done` holds (checked every 20 ms, a condition, never a fixed time), failing
/// with `what` after `limit`.
pub fn wait_until(what: &str, limit: std::time::Duration, mut done: impl FnMut() -> bool) {
    let start = std::time::Instant::now();
    while !done() {
        assert!(start.elapsed() < limit, "{what}: not within {limit:?}");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// The `robofish` binary as a child in `dir`, its output captured.
pub fn spawn_robofish(dir: &std::path::Path, args: &[&str]) -> std::process::Child {
    std::process::Command::new(env!("CARGO_BIN_EXE_robofish"))
        .current_dir(dir)
        .args(args)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run robofish")
}

/// Waits for `child` to end within `limit` (killing it and failing otherwise): a hang is a
/// failure, never a stuck suite.
pub fn finish_within(
    mut child: std::process::Child,
    limit: std::time::Duration,
    what: &str,
) -> std::process::Output {
    let start = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            let o = child.wait_with_output().unwrap();
            panic!("{what}: still running after {limit:?}; {}", output_text(&o));
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

/// Sends `signal` (`INT`, `TERM`, `HUP`, `STOP`, `CONT`, ...) to a process.
pub fn signal(pid: u32, signal: &str) {
    let ok = std::process::Command::new("kill")
        .args([&format!("-{signal}"), &pid.to_string()])
        .status()
        .unwrap();
    assert!(ok.success(), "kill -{signal} {pid}");
}

/// `command` in a process group of its own (so a signal to the group reaches a wrapper and what
/// it runs, as `rerun`, Python's wrapper around the viewer's binary) and with SIGINT and SIGTERM
/// at their default actions: a test run in the background inherits SIGINT ignored, and Python
/// (the wrapper) keeps an ignored SIGINT ignored, so Ctrl-C would never reach the viewer.
pub fn own_group_default_signals(
    command: &mut std::process::Command,
) -> &mut std::process::Command {
    use std::os::unix::process::CommandExt as _;
    command.process_group(0);
    // SAFETY: between fork and exec only async-signal-safe calls: signal(2).
    unsafe {
        command.pre_exec(|| {
            libc::signal(libc::SIGINT, libc::SIG_DFL);
            libc::signal(libc::SIGTERM, libc::SIG_DFL);
            Ok(())
        })
    }
}
