//! Recording costs: what logging one control tick costs the control loop (handing a record to
//! the writer's queue), and the size of a recording per simulated hour at the default rate
//! (50 ticks per second): an hour of a live session on the simulator and at the tank, compacted
//! as the writer leaves it, with the process memory every ten minutes.

use criterion::{Criterion, criterion_group, criterion_main};
use robofish::cli::session::static_info;
use robofish::config::FishFile;
use robofish::recording::TickRecord;
use robofish::recording::writer::Recorder;
use robofish::recording::{Record, RecordingTarget};
use robofish::sim::{RunSpec, run};
use std::time::Instant;

fn bench(c: &mut Criterion) {
    let file = FishFile::prototype();
    let mut spec = RunSpec::new(file.fish.clone());
    spec.duration_s = 60.0;
    let mut records = vec![];
    let mut step = 0u64;
    run(&spec, &mut |s| {
        if step.is_multiple_of(20) {
            records.push(TickRecord::from_headless_step(
                step / 20,
                s,
                &spec.settings,
                &file.calibration,
            ));
        }
        step += 1;
    })
    .unwrap();
    let path = std::env::temp_dir().join(format!("robofish-bench-rec-{}.rrd", std::process::id()));

    // The control loop's cost: building and queueing one tick's record. A fresh recorder per
    // batch keeps the queue from filling (a full queue drops, which is cheaper still).
    c.bench_function("log one tick (control-loop side)", |b| {
        b.iter_custom(|iters| {
            let _ = std::fs::remove_file(&path);
            let recorder = Recorder::start(
                &RecordingTarget::file(path.clone()),
                static_info(&file, "sim", 50.0),
            )
            .unwrap();
            let log = recorder.handle();
            let mut total = std::time::Duration::ZERO;
            for i in 0..iters {
                let r = records[(i as usize) % records.len()].clone();
                let t = Instant::now();
                log.log(Record::Tick(r));
                total += t.elapsed();
                if i % 2048 == 2047 {
                    std::thread::sleep(std::time::Duration::from_millis(20));
                }
            }
            drop(log);
            recorder.finish();
            total
        })
    });

    let _ = std::fs::remove_file(&path);
    session_sizes(&file);
}

/// The writer's memory: the resident set of this process, in MB.
fn rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmRSS:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map_or(0.0, |kb| kb / 1024.0)
}

/// An hour of a live session at 50 Hz, on the simulator and at the tank, with the wall clock
/// and the once-a-second live metrics a live session records: the file's size after the writer
/// compacts it, and the process's memory every ten minutes of it.
fn session_sizes(file: &FishFile) {
    use robofish::sim::live_metrics::LiveValues;
    use robofish::tank::link::{LinkHealth, LinkState};
    const HOUR_TICKS: u64 = 50 * 3600;
    for backend in ["sim", "tank"] {
        let path = std::env::temp_dir().join(format!(
            "robofish-bench-hour-{backend}-{}.rrd",
            std::process::id()
        ));
        let recorder = Recorder::start_lossless(
            &RecordingTarget::file(path.clone()),
            static_info(file, backend, 50.0),
        )
        .unwrap();
        let log = recorder.handle();
        let mut rss = vec![];
        let mut spec = RunSpec::new(file.fish.clone());
        spec.duration_s = 3600.0;
        let mut step = 0u64;
        let t0 = 1_797_000_000.0;
        let started = Instant::now();
        run(&spec, &mut |s| {
            if !step.is_multiple_of(20) {
                step += 1;
                return;
            }
            let tick = step / 20;
            step += 1;
            let mut r = TickRecord::from_headless_step(tick, s, &spec.settings, &file.calibration);
            r.unix_time_s = Some(t0 + r.time_s);
            if backend == "tank" {
                r.physics = None;
                r.link = Some(LinkHealth {
                    state: LinkState::Ok,
                    rtt_ms: Some(2.0 + (tick % 7) as f64 * 0.1),
                    host_rx_errors: tick / 100_000,
                    board_rx_errors: 0,
                    unacknowledged: tick % 2,
                    board_armed: true,
                    board_estop: false,
                    reconnects: 0,
                });
            }
            log.log(Record::Tick(r));
            if tick.is_multiple_of(50) && backend == "sim" {
                log.log(Record::LiveMetrics {
                    tick,
                    time_s: s.time_s,
                    values: LiveValues {
                        speed_m_s: 0.4,
                        speed_bl_s: 0.55,
                        strouhal: Some(0.3),
                        yaw_amplitude_deg: 5.0,
                        lighthill_efficiency: Some(0.8),
                        froude_efficiency: Some(0.6),
                        mean_power_w: 0.5,
                        cost_of_transport_j_m: Some(1.2),
                    },
                });
            }
            if tick > 0 && tick.is_multiple_of(HOUR_TICKS / 6) {
                rss.push(rss_mb());
            }
        })
        .unwrap();
        drop(log);
        assert_eq!(
            recorder.finish().0,
            0,
            "the size measurement must not drop records"
        );
        let bytes = std::fs::metadata(&path).unwrap().len();
        let _ = std::fs::remove_file(&path);
        println!(
            "recording size, a live session at 50 Hz on the {backend}: {:.1} MB per hour (compacted; written in {:.1} s); process memory at 10, 20, ..., 60 min: {} MB",
            bytes as f64 / 1e6,
            started.elapsed().as_secs_f64(),
            rss.iter()
                .map(|m| format!("{m:.0}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
