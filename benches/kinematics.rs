//! `robofish kinematics`' cost against the track's length: an exactly known travelling wave
//! (five points, 1 mm of noise) of 3 000, 10 000 and 30 000 frames at 30 fps (100 s to 17
//! minutes), and an hour at 60 fps (216 000 frames; `ROBOFISH_BENCH_MAX_FRAMES` leaves out
//! the longer); the whole-window analysis and the cut into tail
//! beats each timed three times, the median printed, and the time per frame, which stays flat
//! when the cost is linear. Not criterion: one sample of the hour is seconds.

use robofish::tracks::kinematics::{KinematicsOptions, analyse, per_beat};
use robofish::tracks::{Track, TrackFrame};
use std::f64::consts::PI;
use std::time::Instant;

/// A 0.74 m fish at 0.3 m/s, beating at 1.2 Hz, its wave 0.9 m long, tracked at `fps`.
fn track(frames: usize, fps: f64) -> Track {
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut noise = move || {
        // A Gaussian of 1 mm from two uniforms (Box-Muller) of a xorshift.
        let mut u = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let (a, b) = (u().max(1e-300), u());
        1e-3 * (-2.0 * a.ln()).sqrt() * (2.0 * PI * b).cos()
    };
    let names = ["snout", "body1", "body2", "peduncle", "tail"];
    let frames = (0..frames)
        .map(|f| {
            let t = f as f64 / fps;
            let points_m = (0..names.len())
                .map(|p| {
                    let s = 0.74 * p as f64 / 4.0;
                    let lateral = (0.01 + 0.12 * s * s) * (2.0 * PI * (s / 0.9 - 1.2 * t)).sin();
                    Some([0.3 * t - s + noise(), lateral + noise()])
                })
                .collect();
            TrackFrame {
                frame: f as i64,
                time_s: t,
                points_m,
            }
        })
        .collect();
    Track {
        point_names: names.iter().map(|n| n.to_string()).collect(),
        frames,
    }
}

fn median_s(mut f: impl FnMut()) -> f64 {
    let mut times: Vec<f64> = (0..3)
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed().as_secs_f64()
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[1]
}

fn main() {
    println!("kinematics: median of 3, one core");
    println!(
        "  {:>8} {:>5} {:>10} {:>12} {:>10} {:>12}  found",
        "frames", "fps", "analyse s", "us a frame", "beats s", "us a frame"
    );
    // ROBOFISH_BENCH_MAX_FRAMES leaves out the longer tracks (for a slower build to compare).
    let most: usize = std::env::var("ROBOFISH_BENCH_MAX_FRAMES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(usize::MAX);
    for (frames, fps) in [
        (3_000, 30.0),
        (10_000, 30.0),
        (30_000, 30.0),
        (216_000, 60.0),
    ] {
        if frames > most {
            continue;
        }
        let track = track(frames, fps);
        let options = KinematicsOptions::default();
        let mut found = None;
        let analyse_s = median_s(|| found = Some(analyse(&track, &options).unwrap()));
        let k = found.unwrap();
        let mut beats = 0;
        let beats_s = median_s(|| beats = per_beat(&track, &options, &k).len());
        println!(
            "  {frames:>8} {fps:>5} {analyse_s:>10.3} {:>12.2} {beats_s:>10.3} {:>12.2}  {:.4} Hz, \
             {beats} beats, tail {:.1} mm",
            1e6 * analyse_s / frames as f64,
            1e6 * beats_s / frames as f64,
            k.frequency_hz,
            1e3 * k.tail_amplitude_m
        );
    }
}
