//! The camera's costs on one core: frames a second the tracker keeps up with at 1080p and 720p
//! (a fish swimming through the view, tracked in the window around its last pose, as at the
//! tank), the same for a whole-frame search (after a loss), and the frame-to-pose latency (a
//! frame handed to the tracker to its pose). The synthetic camera renders the frames, with a
//! real camera's noise, blur and JPEG artefacts, before the timing starts.

#[allow(dead_code)]
#[path = "../tests/common/camera_rig.rs"]
mod camera_rig;

use camera_rig as rig;
use criterion::{Criterion, criterion_group, criterion_main};
use robofish::config::FishFile;
use robofish::vision::Frame;
use robofish::vision::camera::{Camera, Intrinsics};
use robofish::vision::detect::TagDetector;
use robofish::vision::film::{Manoeuvre, Scene, film};
use robofish::vision::source::{FrameSource, SyntheticSource};
use robofish::vision::synthetic::SyntheticCamera;
use robofish::vision::tracker::Tracker;
use std::time::{Duration, Instant};

/// The rig's camera at `scale` of its 1920 x 1080 resolution (the same view).
fn camera_at(scale: f64) -> (SyntheticCamera, usize, usize) {
    let l = rig::lens();
    let lens = Intrinsics {
        fx_px: l.fx_px * scale,
        fy_px: l.fy_px * scale,
        cx_px: l.cx_px * scale,
        cy_px: l.cy_px * scale,
        ..l
    };
    let camera = Camera::overhead(
        lens,
        rig::CENTRE_M.0,
        rig::CENTRE_M.1,
        rig::HEIGHT_M,
        0.0,
        0.02,
    );
    let (w, h) = (
        (rig::WIDTH as f64 * scale) as usize,
        (rig::HEIGHT as f64 * scale) as usize,
    );
    let file = FishFile::prototype();
    let cam = SyntheticCamera::new(
        camera,
        w,
        h,
        &rig::floor_tags(),
        rig::MARKER_HEIGHT_M,
        file.markers.unwrap(),
        file.fish.links.map(|l| l.length_m),
        [0.09, 0.07, 0.05],
        rig::realistic(5),
    )
    .unwrap();
    (cam, w, h)
}

fn frames_at(scale: f64) -> Vec<Frame> {
    let (cam, _, _) = camera_at(scale);
    let fish = FishFile::prototype().fish;
    let scene = Scene {
        manoeuvre: Manoeuvre::Turning { steering_rad: 0.2 },
        warm_up_s: 6.0,
        duration_s: 1.6,
        fps: 30.0,
        centre_m: nalgebra::Vector2::new(0.77, 0.43),
        heading_rad: 0.0,
    };
    let mut source = SyntheticSource::of_samples(cam, film(&fish, &scene).unwrap());
    std::iter::from_fn(|| source.next_frame().unwrap()).collect()
}

fn tracker_for(first: &Frame) -> Tracker {
    let tank = rig::tank(false);
    let file = FishFile::prototype();
    Tracker::new(
        rig::floor_map(&tank, first),
        file.markers.unwrap(),
        tank.marker_height_m,
        file.fish,
    )
}

fn median_s(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn p99_s(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() as f64 * 0.99) as usize).min(v.len() - 1)]
}

fn tracking(c: &mut Criterion) {
    // The detector runs on the calling thread alone (one core, as the camera thread has at
    // the tank).
    for (name, scale) in [("1080p", 1.0), ("720p", 2.0 / 3.0)] {
        let frames = frames_at(scale);
        let mut tracker = tracker_for(&frames[0]);
        // The frame-to-pose latency over the run, tracked frame after frame.
        let mut latencies = vec![];
        let mut found = 0;
        for f in &frames {
            let t = Instant::now();
            found += usize::from(tracker.track(f).pose().is_some());
            latencies.push(t.elapsed().as_secs_f64());
        }
        let median = median_s(latencies.clone());
        println!(
            "camera {name}: tracking {:.0} frames a second on one core (median {:.2} ms a frame, \
             p99 latency {:.2} ms, {found}/{} found)",
            1.0 / median,
            median * 1e3,
            p99_s(latencies) * 1e3,
            frames.len()
        );
        let mut whole = vec![];
        let mut detector = TagDetector::new();
        for f in frames.iter().take(10) {
            let t = Instant::now();
            let _ = detector.detect(f, (0, 0), 2.0);
            whole.push(t.elapsed().as_secs_f64());
        }
        let whole_median = median_s(whole);
        println!(
            "camera {name}: a whole-frame search (after a loss) {:.1} ms, {:.0} frames a second",
            whole_median * 1e3,
            1.0 / whole_median
        );
        let mut group = c.benchmark_group(format!("camera_{name}"));
        group
            .sample_size(20)
            .measurement_time(Duration::from_secs(5));
        let mut i = 0;
        group.bench_function("track_frame", |b| {
            b.iter(|| {
                i = (i + 1) % frames.len();
                tracker.track(&frames[i])
            })
        });
        group.bench_function("whole_frame_search", |b| {
            b.iter(|| detector.detect(&frames[0], (0, 0), 2.0))
        });
        group.finish();
    }
}

/// The dry run's camera as the live loop runs it: each frame drawn from the simulated fish
/// (`render_live`) and tracked, on one core, on the dry run's own floor (1080p) and on a walled
/// 4 x 3 m tank's (3200 x 2400). A real camera gives 30 frames a second; so must this one.
fn dry_run_camera(_c: &mut Criterion) {
    use robofish::vision::dry_run::{DryRunFloor, DryRunTank};
    let one_core = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let file = FishFile::prototype();
    for (name, place) in [
        ("1080p dry-run floor", DryRunFloor::WRAPPED),
        (
            "4 x 3 m walled floor",
            DryRunFloor::walled((4.0, 3.0)).unwrap(),
        ),
    ] {
        let tank = DryRunTank::on(&file, place).unwrap();
        let mut tracker = Tracker::new(
            tank.floor.clone(),
            tank.markers,
            tank.tank.marker_height_m,
            file.fish.clone(),
        );
        let scene = Scene {
            manoeuvre: Manoeuvre::Turning { steering_rad: 0.2 },
            warm_up_s: 6.0,
            duration_s: 2.0,
            fps: 30.0,
            centre_m: nalgebra::Vector2::new(place.floor_m.0 / 2.0, place.floor_m.1 / 2.0),
            heading_rad: 0.0,
        };
        let samples = film(&file.fish, &scene).unwrap();
        let (mut render_s, mut track_s, mut found) = (vec![], vec![], 0);
        for (i, s) in samples.iter().enumerate() {
            let t = Instant::now();
            let frame = one_core.install(|| tank.camera.render_live(&s.truth, s.time_s, i as u64));
            render_s.push(t.elapsed().as_secs_f64());
            let t = Instant::now();
            found += usize::from(tracker.track(&frame).pose().is_some());
            track_s.push(t.elapsed().as_secs_f64());
        }
        let (r, k) = (median_s(render_s), median_s(track_s));
        println!(
            "dry-run camera, {name} ({}x{}): drawn in {:.2} ms, tracked in {:.2} ms: {:.0} \
             frames a second on one core, the goal 30 ({found}/{} found)",
            place.image_px.0,
            place.image_px.1,
            r * 1e3,
            k * 1e3,
            1.0 / (r + k),
            samples.len()
        );
    }
}

criterion_group!(benches, dry_run_camera, tracking);
criterion_main!(benches);
