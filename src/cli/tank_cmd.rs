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
}

#[derive(Clone, Debug, Args)]
pub struct EmulateArgs {
    /// Where to publish the virtual board's port (a symlink to its pseudo-terminal)
    #[arg(long, value_name = "PATH", default_value = "/tmp/robofish-emulator")]
    pub path: PathBuf,
    /// Fish description file, for the pulse limits [default: the built-in one]
    #[arg(long, value_name = "FILE")]
    pub fish: Option<PathBuf>,
}

pub fn tank(args: TankArgs) -> anyhow::Result<()> {
    require_terminal()?;
    let file = load_fish(args.fish.as_deref())?;
    check_rate_hz(args.rate.rate_hz)?;
    let backend = TankBackend::connect(&args.port, file.fish.clone(), file.calibration)
        .map_err(|e| UsageError(e.to_string()))?;
    let start = SwimSettings::defaults(&file.fish);
    let hydro = crate::model::HydroModel::Lighthill;
    crate::tui::runtime::run(crate::tui::runtime::TuiConfig {
        start,
        hydro,
        backend: Box::new(backend),
        control_rate_hz: args.rate.rate_hz,
        recording: args.record.target("tank"),
        info: static_info(&file, "tank", args.rate.rate_hz),
        fish: file,
        profile: None,
    })
}

pub fn emulate(args: EmulateArgs) -> anyhow::Result<()> {
    let file = load_fish(args.fish.as_deref())?;
    let emulator = Emulator::start(&args.path, board_limits(&file), servo_rate_us_per_s(&file))
        .map_err(|e| {
            anyhow::anyhow!("cannot start the emulator at {}: {e}", args.path.display())
        })?;
    // The port for scripts; the emulator goes on whether or not anyone reads it.
    let _ = super::output::print_line(&args.path.display().to_string());
    eprintln!(
        "robofish emulate: a virtual robofish board at {} (pty {}); connect with\n  robofish tank --port {}\nCtrl-C stops it.",
        args.path.display(),
        std::fs::read_link(&args.path)
            .map(|p| p.display().to_string())
            .unwrap_or_default(),
        args.path.display()
    );
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    for s in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(s, stop.clone())?;
    }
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
            eprintln!("{line}");
            last = Some(line);
        }
    }
    emulator.stop();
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
