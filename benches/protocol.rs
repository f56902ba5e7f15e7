//! Serial protocol costs: encoding and decoding one frame (a SETPOINT and a TELEMETRY), the
//! line's use at 50 Hz, and the heartbeat round trip through the emulated board on a
//! pseudo-terminal.

use criterion::{Criterion, criterion_group, criterion_main};
use robofish::backends::tank::TankBackend;
use robofish::config::FishFile;
use robofish::control::{Controller, OperatorCommand};
use robofish::live::Stepper;
use robofish::live::timing::Percentiles;
use robofish::model::HydroModel;
use robofish::protocol::{BAUD, FrameDecoder, Message, Telemetry, encode_frame};
use robofish::sim::SwimSettings;
use robofish::tank::emulator::Emulator;
use robofish::tank::fish_limits::{board_limits, servo_rate_us_per_s};
use std::hint::black_box;
use std::time::{Duration, Instant};

fn telemetry() -> Message {
    Message::Telemetry(Telemetry {
        last_seq: 4242,
        echo_ms: 123_456,
        pulses_us: vec![1500, 1712],
        rx_errors: 0,
        armed: true,
        estop_latched: false,
        watchdog_tripped: false,
        watchdog_reset: false,
        loop_time_us: 412,
    })
}

fn bench(c: &mut Criterion) {
    let setpoint = Message::Setpoint(vec![1623, 1377]);
    c.bench_function("encode SETPOINT frame", |b| {
        b.iter(|| encode_frame(black_box(77), black_box(&setpoint)))
    });
    let frame = encode_frame(77, &telemetry());
    let mut decoder = FrameDecoder::default();
    c.bench_function("decode TELEMETRY frame", |b| {
        b.iter(|| decoder.push(black_box(&frame)))
    });

    let up = encode_frame(1, &setpoint).len()
        + encode_frame(1, &Message::Heartbeat { host_time_ms: 1 }).len();
    let down = 2 * frame.len();
    let line = f64::from(BAUD) / 10.0;
    println!(
        "line at 50 Hz, 115200 baud 8N1: host to board {} B/tick = {:.1} % of the line, board to host {} B/tick = {:.1} %",
        up,
        100.0 * 50.0 * up as f64 / line,
        down,
        100.0 * 50.0 * down as f64 / line
    );

    // The heartbeat's round trip through the emulator, 10 s at 50 Hz.
    let file = FishFile::prototype();
    let path = std::env::temp_dir().join(format!("robofish-bench-emu-{}", std::process::id()));
    let emulator = Emulator::start(&path, board_limits(&file), servo_rate_us_per_s(&file)).unwrap();
    let backend = TankBackend::connect(&path, file.fish.clone(), file.calibration).unwrap();
    let start = SwimSettings::defaults(&file.fish);
    let controller = Controller::new(file.fish.clone(), file.limits, start, HydroModel::Lighthill);
    let mut stepper = Stepper::new(controller, backend);
    stepper.apply(OperatorCommand::Arm);
    let mut rtts = vec![];
    for _ in 0..500 {
        let t = Instant::now();
        let s = stepper.step(0.02).unwrap();
        if let Some(r) = s.telemetry.link.and_then(|l| l.rtt_ms) {
            rtts.push(r * 1e3);
        }
        std::thread::sleep(Duration::from_millis(20).saturating_sub(t.elapsed()));
    }
    emulator.stop();
    let p = Percentiles::of(&rtts);
    println!(
        "heartbeat round trip through the emulator (pty): p50 {:.2} ms, p99 {:.2} ms over {} ticks (the board's telemetry time stamps in whole ms)",
        p.p50_us / 1e3,
        p.p99_us / 1e3,
        p.count
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
