//! Recording costs: what logging one control tick costs the control loop (handing a record to
//! the writer's queue), and the size of a recording per simulated hour at the default rate
//! (50 ticks per second), measured on a 60 s simulated session and scaled.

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
                spec.fish.links[0].length_m,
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
            let recorder = Recorder::start(
                &RecordingTarget::File(path.clone()),
                static_info(&file, "sim", 50.0),
            )
            .unwrap();
            let log = recorder.handle();
            let mut total = std::time::Duration::ZERO;
            for i in 0..iters {
                let r = records[(i as usize) % records.len()].clone();
                let t = Instant::now();
                log.log(Record::Tick(Box::new(r)));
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

    let recorder = Recorder::start(
        &RecordingTarget::File(path.clone()),
        static_info(&file, "sim", 50.0),
    )
    .unwrap();
    let log = recorder.handle();
    let t = Instant::now();
    for r in &records {
        log.log(Record::Tick(Box::new(r.clone())));
        // The live loop sends one record per 20 ms; here the writer is given time to keep up.
        if r.tick % 500 == 499 {
            std::thread::sleep(std::time::Duration::from_millis(200));
        }
    }
    drop(log);
    let dropped = recorder.finish();
    assert_eq!(dropped, 0, "the size measurement must not drop records");
    let wall = t.elapsed().as_secs_f64();
    let bytes = std::fs::metadata(&path).unwrap().len();
    let _ = std::fs::remove_file(&path);
    println!(
        "recording size: {} ticks (60 simulated s at 50 Hz) -> {:.2} MB, {:.0} MB per simulated hour; written in {:.2} s, {} dropped",
        records.len(),
        bytes as f64 / 1e6,
        bytes as f64 / 1e6 * 60.0,
        wall,
        dropped
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
