//! `robofish tank`, `robofish emulate` and `robofish ports`: the robot, its emulator, and the
//! serial ports to find it on.

use super::UsageError;
use super::args::{check_rate_hz, load_fish, require_terminal};
use super::output::outln;
use super::session::{RateArgs, RecordArgs, static_info};
use crate::backends::tank::TankBackend;
use crate::sim::SwimSettings;
use crate::tank::emulator::Emulator;
use crate::tank::fish_limits::{board_limits, servo_rate_us_per_s};
use clap::Args;
use std::path::PathBuf;

#[derive(Clone, Debug, Args)]
pub struct TankArgs {
    /// The Arduino's serial port, e.g. /dev/ttyACM0 (see `robofish ports`)
    #[arg(long, value_name = "PATH")]
    pub port: PathBuf,
    /// Fish description file (with the servo calibration) [default: the built-in one]
    #[arg(long, value_name = "FILE")]
    pub fish: Option<PathBuf>,
    #[command(flatten)]
    pub rate: RateArgs,
    #[command(flatten)]
    pub record: RecordArgs,
    #[command(flatten)]
    pub camera: super::camera_args::CameraArgs,
    /// The closed loop's goal on the camera's floor (tank metres, X,Y): `G` swims there
    #[arg(long, value_name = "X,Y", value_parser = super::args::parse_point, allow_hyphen_values = true, requires = "camera")]
    pub goal: Option<crate::model::Vec2>,
}

#[derive(Clone, Debug, Args)]
pub struct EmulateArgs {
    /// Where to publish the virtual board's port (a symlink to its pseudo-terminal)
    #[arg(long, value_name = "PATH", default_value = "/tmp/robofish-emulator")]
    pub path: PathBuf,
    /// Fish description file, for the pulse limits [default: the built-in one]
    #[arg(long, value_name = "FILE")]
    pub fish: Option<PathBuf>,
    /// Run this compiled firmware (`make -C firmware`: firmware/build/robofish.elf) on a
    /// simulated Uno instead of the Rust emulator; the board's limits are then the firmware's
    /// own. Needs robofish built with `--features firmware-sim`
    #[arg(long, value_name = "ELF")]
    pub firmware: Option<PathBuf>,
}

pub fn tank(args: TankArgs) -> anyhow::Result<()> {
    let file = load_fish(args.fish.as_deref())?;
    check_rate_hz(args.rate.rate_hz)?;
    args.record.refuse_inputs(
        super::session::session_reads(&file, &args.camera).reads("--port", &args.port),
    )?;
    // The camera is checked before the terminal and the board: a wrong flag says so anywhere.
    let camera = args.camera.session_camera(&file)?;
    let guidance = camera
        .as_ref()
        .map(|c| c.guidance(&file, args.goal))
        .transpose()?;
    require_terminal()?;
    let backend = TankBackend::connect(&args.port, file.fish.clone(), file.calibration)
        .map_err(|e| UsageError(e.to_string()))?;
    let start = SwimSettings::defaults(&file.fish);
    let hydro = crate::model::HydroModel::Lighthill;
    let mut info = static_info(&file, "tank", args.rate.rate_hz);
    info.floor_m = camera.as_ref().map(|c| c.floor_m);
    info.camera_video = camera.as_ref().is_some_and(|c| c.video);
    crate::tui::runtime::run(crate::tui::runtime::TuiConfig {
        start,
        hydro,
        backend: Box::new(backend),
        control_rate_hz: args.rate.rate_hz,
        recording: args.record.target("tank"),
        info,
        fish: file,
        profile: None,
        camera: camera.map(|c| c.setup),
        guidance,
    })
}

pub fn emulate(args: EmulateArgs) -> anyhow::Result<()> {
    if let Some(elf) = &args.firmware {
        return emulate_firmware(&args.path, elf);
    }
    let file = load_fish(args.fish.as_deref())?;
    // Before the port is published: a signal sent as soon as it appears must stop the board
    // and remove its link, never be lost (or kill it with the link left behind).
    let stop = stop_on_signal()?;
    let emulator = Emulator::start(&args.path, board_limits(&file), servo_rate_us_per_s(&file))
        .map_err(|e| board_start_error("the emulator", &args.path, e))?;
    announce_port(&args.path, "a virtual robofish board");
    let mut last = None;
    while !stop.load(std::sync::atomic::Ordering::Relaxed) {
        std::thread::sleep(std::time::Duration::from_millis(200));
        let s = emulator.status();
        let line = format!(
            "{} pulses {:?} us, servos {:?} us, {} frames, {} rejected",
            if s.estop_latched {
                "E-STOP"
            } else if s.armed {
                "ARMED"
            } else {
                "disarmed"
            },
            s.commanded_us,
            s.servo_us
                .iter()
                .map(|v| v.round() as i64)
                .collect::<Vec<_>>(),
            s.frames,
            s.rx_errors
        );
        if last.as_ref() != Some(&line) {
            super::output::warn_line(&line);
            last = Some(line);
        }
    }
    emulator.stop();
    Ok(())
}

/// A virtual board that could not start: a `--path` that cannot be used is the user's to fix
/// (exit 2, as every usage error); a pseudo-terminal the system would not give is not.
fn board_start_error(what: &str, path: &std::path::Path, e: std::io::Error) -> anyhow::Error {
    use std::io::ErrorKind::*;
    let text = format!("cannot start {what} at {}: {e}", path.display());
    match e.kind() {
        Other | OutOfMemory | Interrupted => anyhow::anyhow!(text),
        _ => UsageError(text).into(),
    }
}

fn stop_on_signal() -> anyhow::Result<std::sync::Arc<std::sync::atomic::AtomicBool>> {
    Ok(super::signals::StopSignals::install()?.flag())
}

fn announce_port(path: &std::path::Path, what: &str) {
    // The port for scripts; the board goes on whether or not anyone reads it.
    let _ = super::output::print_line(&path.display().to_string());
    super::output::warn_line(&format!(
        "robofish emulate: {what} at {} (pty {}); connect with
  robofish tank --port {}
Ctrl-C stops it.",
        path.display(),
        std::fs::read_link(path)
            .map(|p| p.display().to_string())
            .unwrap_or_default(),
        path.display()
    ));
}

#[cfg(not(feature = "firmware-sim"))]
fn emulate_firmware(_path: &std::path::Path, elf: &std::path::Path) -> anyhow::Result<()> {
    Err(UsageError(format!(
        "--firmware {}: this robofish was built without the simulated Uno; build it with\n  \
         apt-get install -y simavr libsimavr-dev libelf-dev\n  \
         cargo run --release --features firmware-sim -- emulate --firmware {}",
        elf.display(),
        elf.display()
    ))
    .into())
}

#[cfg(feature = "firmware-sim")]
fn emulate_firmware(path: &std::path::Path, elf: &std::path::Path) -> anyhow::Result<()> {
    use crate::tank::avr::board::FirmwareBoard;
    crate::tank::avr::check_firmware_elf(elf).map_err(|e| UsageError(format!("--firmware {e}")))?;
    // Before the port is published, as for the emulator.
    let stop = stop_on_signal()?;
    let board = FirmwareBoard::start(path, elf, false)
        .map_err(|e| board_start_error("the simulated Uno", path, e))?;
    announce_port(
        path,
        &format!("the firmware {} on a simulated Uno", elf.display()),
    );
    let mut last = None;
    while !stop.load(std::sync::atomic::Ordering::Relaxed) {
        std::thread::sleep(std::time::Duration::from_millis(200));
        let s = board.status();
        if let Some(e) = &s.crashed {
            anyhow::bail!("{e}");
        }
        let pins = s
            .pulses_us
            .map(|p| p.map_or("-".to_string(), |p| format!("{p:.1}")));
        let state = match &s.telemetry {
            Some(t) if t.estop_latched => "E-STOP",
            Some(t) if t.armed => "ARMED",
            Some(_) => "disarmed",
            None => "booting",
        };
        let line = format!(
            "{state} pins {} / {} us, {} frames from the host, {} rejected, loop {} us, {} resets",
            pins[0],
            pins[1],
            s.host_frames,
            s.telemetry.as_ref().map_or(0, |t| t.rx_errors),
            s.telemetry.as_ref().map_or(0, |t| t.loop_time_us),
            s.resets,
        );
        if last.as_ref() != Some(&line) {
            super::output::warn_line(&line);
            last = Some(line);
        }
    }
    let s = board.status();
    super::output::warn_line(&format!(
        "simulated {:.1} s; peak stack {} bytes; at most {:.1} ms behind real time",
        s.sim_time_s, s.peak_stack_bytes, s.max_behind_ms
    ));
    board.stop();
    Ok(())
}

/// USB vendor ids of Arduino boards and their common clones.
const ARDUINO_VIDS: [(u16, &str); 3] = [
    (0x2341, "Arduino"),
    (0x2A03, "Arduino (.org)"),
    (0x1A86, "CH340 clone"),
];

pub fn ports() -> anyhow::Result<()> {
    let ports = serialport::available_ports()
        .map_err(|e| anyhow::anyhow!("cannot list serial ports: {e}"))?;
    if ports.is_empty() {
        outln!("no serial ports found");
    }
    for p in ports {
        match p.port_type {
            serialport::SerialPortType::UsbPort(u) => {
                let arduino = ARDUINO_VIDS
                    .iter()
                    .find(|(vid, _)| *vid == u.vid)
                    .map(|(_, n)| *n);
                outln!(
                    "{}  USB {:04x}:{:04x}  {} {}{}",
                    p.port_name,
                    u.vid,
                    u.pid,
                    u.manufacturer.unwrap_or_default(),
                    u.product.unwrap_or_default(),
                    arduino.map_or(String::new(), |n| format!("  <- {n}"))
                );
            }
            other => outln!("{}  {:?}", p.port_name, other),
        }
    }
    Ok(())
}
