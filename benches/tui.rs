//! The live interface's costs: the time to draw one frame (120x40, a swimming fish), and, with
//! the real control loop, recording and 30 fps drawing all running for a 60 s session, the
//! control loop's tick lateness (p50, p99, max) and the delay from a key press to the tick that
//! carries its command: on the simulator and at the tank (the Rust emulator on a pty), each on
//! an idle machine and with both cores loaded by a competing process, and each with the
//! synthetic 1080p camera tracked on its own thread beside it (its frames a second and
//! frame-to-pose latency printed too); and the time the interface spends engaging the closed
//! loop in a walled tank. `ROBOFISH_BENCH_SECONDS` shortens the sessions.

use criterion::{Criterion, criterion_group, criterion_main};
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use robofish::backends::sim::SimBackend;
use robofish::cli::session::static_info;
use robofish::config::FishFile;
use robofish::control::{Controller, OperatorCommand, Param};
use robofish::live::timing::Percentiles;
use robofish::live::{Snapshot, Stepper, spawn};
use robofish::model::{FishModel, HydroModel, ServoModel};
use robofish::recording::RecordingTarget;
use robofish::recording::writer::Recorder;
use robofish::sim::SwimSettings;
use robofish::tui::app::App;
use robofish::tui::view;
use std::time::{Duration, Instant};

fn parts() -> (FishFile, Controller, SimBackend) {
    let file = FishFile::prototype();
    let start = SwimSettings::defaults(&file.fish);
    let model = FishModel::new(file.fish.clone(), HydroModel::Lighthill, ServoModel::Lag);
    let backend = SimBackend::new(model, &start, file.dt_s, file.calibration).unwrap();
    let controller = Controller::new(file.fish.clone(), file.limits, start, HydroModel::Lighthill);
    (file, controller, backend)
}

fn swimming_app() -> App {
    let (file, controller, backend) = parts();
    let mut app = App::new("sim", file, None);
    let mut stepper = Stepper::new(controller, backend);
    stepper.apply(OperatorCommand::Arm);
    for _ in 0..500 {
        app.on_snapshot(stepper.step(0.02).unwrap());
    }
    app
}

fn draw_time(c: &mut Criterion) {
    let app = swimming_app();
    let mut terminal = Terminal::new(TestBackend::new(120, 40)).unwrap();
    c.bench_function("draw one frame 120x40", |b| {
        b.iter(|| {
            terminal.draw(|f| view::draw(f, &app)).unwrap();
        })
    });
}

#[path = "../tests/common/cpu_load.rs"]
mod cpu_load;

/// Two busy processes, one a core, until dropped.
fn load() -> cpu_load::CpuLoad {
    cpu_load::CpuLoad::start(2)
}

/// A session of the real loop at 50 Hz with recording on, the interface drawing at 30 fps and a
/// key press every 70 to 130 ms, on `backend`.
fn live_loop_figures(at_tank: bool, loaded: bool, camera: bool, seconds: u64) {
    let (file, mut controller, sim_backend) = parts();
    controller.apply(OperatorCommand::Arm);
    let port = std::env::temp_dir().join(format!("robofish-bench-port-{}", std::process::id()));
    let emulator = at_tank.then(|| {
        robofish::tank::emulator::Emulator::start(
            &port,
            robofish::tank::fish_limits::board_limits(&file),
            robofish::tank::fish_limits::servo_rate_us_per_s(&file),
        )
        .unwrap()
    });
    let backend: Box<dyn robofish::backends::Backend> = if at_tank {
        Box::new(
            robofish::backends::tank::TankBackend::connect(
                &port,
                file.fish.clone(),
                file.calibration,
            )
            .unwrap(),
        )
    } else {
        Box::new(sim_backend)
    };
    let _load = loaded.then(load);
    let rrd = std::env::temp_dir().join(format!("robofish-bench-{}.rrd", std::process::id()));
    let recorder = Recorder::start(
        &RecordingTarget::file(rrd.clone()),
        static_info(&file, "sim", 50.0),
    )
    .unwrap();
    let (tx, rx) = std::sync::mpsc::sync_channel::<Snapshot>(256);
    let control = spawn(controller, backend, recorder.handle(), 50.0, tx);
    let slot = robofish::live::camera::PredictedSlot::default();
    let mut camera = camera.then(|| {
        let tank = robofish::vision::dry_run::DryRunTank::new(&file).unwrap();
        let setup = robofish::live::camera::CameraSetup::synthetic(tank, file.fish.clone());
        robofish::live::camera::spawn(setup, slot.clone(), recorder.handle()).unwrap()
    });
    let mut app = App::new("sim", file, Some(rrd.clone()));
    let mut terminal = Terminal::new(TestBackend::new(120, 40)).unwrap();
    let start = Instant::now();
    let mut next_frame = start;
    let mut next_key = start;
    let mut draws = vec![];
    let mut up = true;
    // Key presses at irregular times (a small LCG), so they do not lock onto the tick phase.
    let mut seed: u64 = 0x2545_f491_4f6c_dd1d;
    let mut jitter = move || {
        seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
        Duration::from_micros(70_000 + (seed >> 33) % 60_000)
    };
    let priority = control.priority.label();
    while start.elapsed() < Duration::from_secs(seconds) {
        while let Ok(s) = rx.try_recv() {
            if let Some(p) = &s.telemetry.physics {
                slot.set(robofish::live::camera::PredictedFish {
                    tick: s.tick,
                    time_s: s.time_s,
                    received: Instant::now(),
                    chain: p.chain,
                });
            }
            app.on_snapshot(s);
        }
        if let Some(c) = &mut camera {
            while let Ok(e) = c.events.try_recv() {
                app.on_camera(e);
            }
        }
        let now = Instant::now();
        if now >= next_key {
            let delta = if up { 0.05 } else { -0.05 };
            up = !up;
            control.send(OperatorCommand::Adjust {
                param: Param::Frequency,
                delta,
            });
            next_key += jitter();
        }
        if now >= next_frame {
            let t = Instant::now();
            terminal.draw(|f| view::draw(f, &app)).unwrap();
            draws.push(t.elapsed().as_secs_f64() * 1e6);
            next_frame += Duration::from_secs_f64(1.0 / 30.0);
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    let summary = control.stop();
    let camera = camera.and_then(|c| c.stop());
    drop(emulator);
    let dropped = recorder.finish().0;
    let size = std::fs::metadata(&rrd).map(|m| m.len()).unwrap_or(0);
    let _ = std::fs::remove_file(&rrd);
    let d = Percentiles::of(&draws);
    println!(
        "live loop on the {}, {}, {}, {seconds} s at 50 Hz with recording and 30 fps drawing, loop at {priority}: {} ticks, tick lateness p50 {:.3} ms p99 {:.3} ms max {:.3} ms, overruns {}",
        if at_tank {
            "tank (emulator)"
        } else {
            "simulator"
        },
        if loaded { "both cores loaded" } else { "idle" },
        if camera.is_some() {
            "with the synthetic 1080p camera"
        } else {
            "no camera"
        },
        summary.ticks,
        summary.lateness.p50_us / 1e3,
        summary.lateness.p99_us / 1e3,
        summary.lateness.max_us / 1e3,
        summary.overruns
    );
    println!(
        "tick work (wake-up to snapshot handed on): p50 {:.3} ms, p99 {:.3} ms, max {:.3} ms at tick {}; the latest start was tick {}",
        summary.work.p50_us / 1e3,
        summary.work.p99_us / 1e3,
        summary.work.max_us / 1e3,
        summary.longest_tick,
        summary.latest_tick
    );
    println!(
        "key press to the tick that sends its command: p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms over {} presses (one tick is 20 ms)",
        summary.command_latency.p50_us / 1e3,
        summary.command_latency.p99_us / 1e3,
        summary.command_latency.max_us / 1e3,
        summary.command_latency.count
    );
    if let Some(c) = camera {
        println!(
            "camera: {} frames in {seconds} s ({:.1} a second), the fish found in {:.1} %; frame to pose p50 {:.1} ms, max {:.1} ms",
            c.frames,
            c.frames as f64 / seconds as f64,
            100.0 * c.found as f64 / c.frames.max(1) as f64,
            c.latency_p50_s * 1e3,
            c.latency_max_s * 1e3
        );
    }
    println!(
        "frame draw while live: p50 {:.3} ms, p99 {:.3} ms over {} frames; recording {} bytes, {} records dropped",
        d.p50_us / 1e3,
        d.p99_us / 1e3,
        d.count,
        size,
        dropped
    );
}

/// Engaging the closed loop in a walled tank (`G` after each of 20 gaits): the time the
/// interface's thread spends on the key, against swimming the gait's fence escapes on the spot
/// (as engaging did before they were swum in the background), in the same run; on an idle
/// machine and with both cores loaded.
fn engage_time(loaded: bool) {
    let _load = loaded.then(load);
    use robofish::control::geofence::Geofence;
    use robofish::live::escape_planner::swim_escapes;
    use robofish::tui::guidance_state::LiveGuidance;
    let file = FishFile::prototype();
    let (_, controller, backend) = parts();
    let mut stepper = Stepper::new(controller, backend);
    stepper.apply(OperatorCommand::Arm);
    let fence = Geofence::of_floor((6.0, 4.0), 0.15);
    let mut guidance = LiveGuidance::new(&file.fish, Some(fence), vec![[5.0, 2.0]]).unwrap();
    let (mut engage_s, mut swim_s) = (vec![], vec![]);
    for k in 0..20 {
        let mut s = stepper.step(0.02).unwrap();
        s.target.frequency_hz = 0.8 + 0.05 * k as f64;
        let head = [1.0, 2.0];
        guidance.on_pose(&robofish::vision::MeasuredPose {
            time_s: s.time_s,
            head_m: head,
            heading_rad: 0.0,
            tail_m: None,
            tail_heading_rad: None,
            bend_rad: None,
            head_tag: robofish::vision::pose::FloorTag {
                centre_m: head,
                angle_rad: 0.0,
                side_m: 0.05,
                decision_margin: 100.0,
            },
            tail_tag: None,
        });
        guidance.tick(&s);
        let t = Instant::now();
        guidance.go(Some(&s)).unwrap();
        engage_s.push(t.elapsed().as_secs_f64());
        guidance.manual();
        let t = Instant::now();
        swim_escapes(&file.fish, &s.target, s.hydro).unwrap();
        swim_s.push(t.elapsed().as_secs_f64());
        guidance.finish_escapes();
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        (v[v.len() / 2], v[v.len() - 1])
    };
    let ((e50, emax), (s50, smax)) = (median(engage_s), median(swim_s));
    println!(
        "engaging the loop in a walled tank, 20 gaits, {}: the key takes {:.3} ms median, {:.3} \
         ms at most; swimming the gait's escapes on the spot took {:.1} ms median, {:.1} ms at \
         most",
        if loaded { "both cores loaded" } else { "idle" },
        e50 * 1e3,
        emax * 1e3,
        s50 * 1e3,
        smax * 1e3
    );
}

fn bench(c: &mut Criterion) {
    draw_time(c);
    engage_time(false);
    engage_time(true);
    let seconds = std::env::var("ROBOFISH_BENCH_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(60);
    for at_tank in [false, true] {
        for loaded in [false, true] {
            for camera in [false, true] {
                live_loop_figures(at_tank, loaded, camera, seconds);
            }
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
