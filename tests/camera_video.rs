//! The measured fish against the simulator's truth, through every kind of frame source: runs
//! (straight, turning, stopping) filmed by the synthetic camera with a real camera's faults
//! (noise of 3 grey levels, 1 px of blur, JPEG at quality 80; 40 mm markers at about 0.8 mm a
//! pixel), encoded by the real ffmpeg (H.264 in MP4) and read back through it, written as a
//! folder of PNG images, and tracked straight from the renderer. The issue of record's bounds:
//! position RMS at most 2 mm, heading RMS at most 0.5 deg, at least 99 % of frames found; with
//! glare or something in the way on 30 % of frames, no pose more than 20 mm off.

mod common;

use common::camera_rig::{self as rig, assert_in_view, encode_mp4, rendered, scene, v};
use robofish::config::FishFile;
use robofish::vision::film::{Manoeuvre, film};
use robofish::vision::source::{FrameSource, ImageFolder, TruthSample, VideoFile};
use robofish::vision::synthetic::Disturbance;
use robofish::vision::tracker::Tracker;
use robofish::vision::{Frame, Measurement};

fn tracker_for(first: &Frame) -> Tracker {
    let tank = rig::tank(true);
    let floor = rig::floor_map(&tank, first);
    let file = FishFile::prototype();
    Tracker::new(
        floor,
        file.markers.unwrap(),
        tank.marker_height_m,
        file.fish,
    )
}

/// Every frame of `source`, tracked (the floor calibrated from the first).
fn track_all(source: &mut dyn FrameSource) -> Vec<(Frame, Measurement)> {
    let mut tracker = None;
    let mut out = vec![];
    while let Some(frame) = source.next_frame().unwrap() {
        let t = tracker.get_or_insert_with(|| tracker_for(&frame));
        let m = t.track(&frame);
        out.push((
            Frame {
                pixels: vec![],
                ..frame
            },
            m,
        ));
    }
    out
}

struct Accuracy {
    found: usize,
    frames: usize,
    rms_mm: f64,
    heading_rms_deg: f64,
    worst_mm: f64,
}

fn accuracy(truth: &[TruthSample], measured: &[(Frame, Measurement)]) -> Accuracy {
    assert_eq!(truth.len(), measured.len(), "one measurement a frame");
    let (mut sq, mut hsq, mut worst, mut found) = (0.0, 0.0, 0.0f64, 0);
    for (t, (frame, m)) in truth.iter().zip(measured) {
        assert!(
            (frame.time_s - t.time_s).abs() < 1e-3,
            "frame {} at {} s, truth {} s",
            frame.index,
            frame.time_s,
            t.time_s
        );
        if let Some(p) = m.pose() {
            found += 1;
            let e = (v(p.head_m[0], p.head_m[1]) - t.truth.centres_m[0]).norm() * 1e3;
            let h = robofish::model::angle::wrap_angle(p.heading_rad - t.truth.angles_rad[0])
                .to_degrees();
            sq += e * e;
            hsq += h * h;
            worst = worst.max(e);
        }
    }
    let n = found.max(1) as f64;
    Accuracy {
        found,
        frames: measured.len(),
        rms_mm: (sq / n).sqrt(),
        heading_rms_deg: (hsq / n).sqrt(),
        worst_mm: worst,
    }
}

fn assert_within_bounds(what: &str, a: &Accuracy) {
    eprintln!(
        "{what}: {}/{} found, position RMS {:.3} mm (worst {:.3}), heading RMS {:.3} deg",
        a.found, a.frames, a.rms_mm, a.worst_mm, a.heading_rms_deg
    );
    assert!(
        a.found * 100 >= a.frames * 99,
        "{what}: {} of {} frames found",
        a.found,
        a.frames
    );
    assert!(a.rms_mm <= 2.0, "{what}: position RMS {} mm", a.rms_mm);
    assert!(
        a.heading_rms_deg <= 0.5,
        "{what}: heading RMS {} deg",
        a.heading_rms_deg
    );
}

/// Frames already rendered, as a source.
struct Rendered(std::vec::IntoIter<Frame>, (usize, usize));
impl FrameSource for Rendered {
    fn next_frame(&mut self) -> Result<Option<Frame>, robofish::vision::source::SourceError> {
        Ok(self.0.next())
    }
    fn size_px(&self) -> (usize, usize) {
        self.1
    }
    fn describe(&self) -> String {
        "rendered".into()
    }
}

#[test]
fn runs_filmed_and_encoded_are_measured_within_the_bounds_through_every_source() {
    let fish = FishFile::prototype().fish;
    let dir = common::temp_dir("camera-video");
    let scenes = [
        ("straight", Manoeuvre::Straight),
        ("turning", Manoeuvre::Turning { steering_rad: 0.25 }),
        ("stopping", Manoeuvre::Stopping),
    ];
    for (i, (name, manoeuvre)) in scenes.into_iter().enumerate() {
        let s = scene(manoeuvre);
        let truth = film(&fish, &s).unwrap();
        assert_in_view(&truth);
        let frames = rendered(&truth, 7 + i as u64);
        let size = (frames[0].width, frames[0].height);

        // Straight from the renderer.
        let direct = track_all(&mut Rendered(frames.clone().into_iter(), size));
        assert_within_bounds(&format!("{name}, synthetic"), &accuracy(&truth, &direct));

        // Through ffmpeg: encoded to H.264, decoded with the file's own frame times.
        let mp4 = dir.join(format!("{name}.mp4"));
        encode_mp4(&frames, s.fps, &mp4, &[]);
        let mut video = VideoFile::open(&mp4).unwrap();
        assert_eq!(video.size_px(), size);
        let through_video = track_all(&mut video);
        assert_within_bounds(&format!("{name}, mp4"), &accuracy(&truth, &through_video));

        // A folder of numbered PNG images (numbered from 1000, as a capture might).
        if name == "turning" {
            let folder = dir.join(name);
            std::fs::create_dir_all(&folder).unwrap();
            for f in &frames {
                rig::save_png(f, &folder.join(format!("frame_{:06}.png", 1000 + f.index)));
            }
            let mut images = ImageFolder::open(&folder, s.fps).unwrap();
            let through_folder = track_all(&mut images);
            assert_within_bounds(
                &format!("{name}, folder"),
                &accuracy(&truth, &through_folder),
            );
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn glare_and_occlusion_lose_frames_and_never_misplace_the_fish() {
    let fish = FishFile::prototype().fish;
    let mut truth = film(&fish, &scene(Manoeuvre::Turning { steering_rad: 0.25 })).unwrap();
    assert_in_view(&truth);
    // 30 % of the frames spoilt: glare or something dark over the head's marker, the tail's, or
    // beside them, of sizes from a fraction of a marker to several.
    let mut spoilt = 0;
    for (i, t) in truth.iter_mut().enumerate() {
        if i % 10 >= 3 {
            continue;
        }
        spoilt += 1;
        let on = if i % 4 < 2 { 0 } else { 2 };
        let (centre, fwd, left) = t.truth.tag_on(on, 0.0);
        let radius_m = [0.01, 0.02, 0.035, 0.06][i % 4];
        let centre_m = centre + fwd * (0.01 * (i % 3) as f64) + left * (0.008 * (i % 5) as f64);
        t.disturbance = Some(if i % 2 == 0 {
            Disturbance::Glare { centre_m, radius_m }
        } else {
            Disturbance::Occlusion { centre_m, radius_m }
        });
    }
    let frames = rendered(&truth, 99);
    let size = (frames[0].width, frames[0].height);
    let measured = track_all(&mut Rendered(frames.into_iter(), size));
    let a = accuracy(&truth, &measured);
    eprintln!(
        "{spoilt} of {} frames spoilt: {} found, worst {:.3} mm, RMS {:.3} mm",
        truth.len(),
        a.found,
        a.worst_mm,
        a.rms_mm
    );
    assert!(a.worst_mm <= 20.0, "a pose {} mm off", a.worst_mm);
    // The frames left clean are all found.
    let clean_found = truth
        .iter()
        .zip(&measured)
        .filter(|(t, (_, m))| t.disturbance.is_none() && m.pose().is_some())
        .count();
    assert_eq!(clean_found, truth.len() - spoilt);
}

/// Something over the tail's marker in each of `frames`.
fn cover_tail(frames: &mut [TruthSample]) {
    for t in frames {
        let (centre_m, _, _) = t.truth.tag_on(2, 0.0);
        t.disturbance = Some(Disturbance::Occlusion {
            centre_m,
            radius_m: 0.04,
        });
    }
}

/// `truth` rendered (noise from `seed`) and tracked, the head found in every frame: whether
/// each frame's pose has its tail.
fn tail_seen(truth: &[TruthSample], seed: u64) -> Vec<bool> {
    let frames = rendered(truth, seed);
    let size = (frames[0].width, frames[0].height);
    let measured = track_all(&mut Rendered(frames.into_iter(), size));
    assert!(
        measured.iter().all(|(_, m)| m.pose().is_some()),
        "the head is found in every frame"
    );
    measured
        .iter()
        .map(|(_, m)| m.pose().is_some_and(|p| p.bend_rad.is_some()))
        .collect()
}

#[test]
fn a_tail_marker_hidden_for_a_while_is_found_again_while_the_head_is_followed() {
    let fish = FishFile::prototype().fish;
    let mut truth = film(&fish, &scene(Manoeuvre::Turning { steering_rad: 0.25 })).unwrap();
    assert_in_view(&truth);
    // Something over the tail's marker for frames 10 to 19 (a third of a second); the head is
    // seen throughout.
    cover_tail(&mut truth[10..20]);
    let with_tail = tail_seen(&truth, 5);
    assert!(with_tail[..10].iter().all(|&b| b), "{with_tail:?}");
    assert!(
        with_tail[10..20].iter().all(|&b| !b),
        "an occluded tail is not measured: {with_tail:?}"
    );
    // Back the first frame it shows again (its window kept where it was), and from then on.
    assert!(with_tail[20..].iter().all(|&b| b), "{with_tail:?}");
}

#[test]
fn a_tail_marker_hidden_longer_than_its_window_is_found_again_within_the_tails_reach() {
    use robofish::vision::tracker::{MAX_WINDOW_AGE_FRAMES, TAIL_SEARCH_EVERY_FRAMES};
    let fish = FishFile::prototype().fish;
    let mut truth = film(&fish, &scene(Manoeuvre::Turning { steering_rad: 0.25 })).unwrap();
    assert_in_view(&truth);
    // The tail's marker covered for longer than its window is kept where it was last seen;
    // meanwhile the fish swims on and turns, so the tail comes back elsewhere.
    let (from, to) = (5, 5 + MAX_WINDOW_AGE_FRAMES as usize + 5);
    cover_tail(&mut truth[from..to]);
    let moved_m =
        (truth[to].truth.tag_on(2, 0.0).0 - truth[from - 1].truth.tag_on(2, 0.0).0).norm();
    assert!(
        moved_m > 0.15,
        "the tail moved only {moved_m} m while covered"
    );
    let with_tail = tail_seen(&truth, 6);
    assert!(with_tail[from..to].iter().all(|&b| !b), "{with_tail:?}");
    // Found again by the search about the head, at the latest a search's period after it shows.
    let back = with_tail[to..]
        .iter()
        .position(|&b| b)
        .expect("the tail is found again");
    assert!(
        back <= TAIL_SEARCH_EVERY_FRAMES as usize,
        "the tail found {back} frames after it showed again: {with_tail:?}"
    );
    assert!(with_tail[to + back..].iter().all(|&b| b), "{with_tail:?}");
}
