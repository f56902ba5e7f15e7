//! `track import` against files written as each tracker writes them (by
//! `tests/tracks/write_tracker_files.py`, with pandas and NumPy, from one known swim): every
//! format comes back to the same metres on the tank's floor and the same gaps, and a broken
//! file is an error naming the file, the line and the field, never a panic or a zero.

mod common;

use common::{output_text, robofish_in, temp_dir};
use proptest::prelude::*;
use robofish::tracks::formats::{self, Choice, Format, ReadOptions};
use robofish::tracks::{ToTank, Track};
use std::path::{Path, PathBuf};
use std::process::Command;

const M_PER_PX: f64 = 0.001;
const BODYPARTS: [&str; 5] = ["snout", "body1", "body2", "peduncle", "tailtip"];

/// The tracker files of one swim, written once into a directory of the test's.
fn tracker_files(name: &str) -> PathBuf {
    let dir = temp_dir(name);
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/tracks/write_tracker_files.py");
    let o = Command::new("python3")
        .arg(&script)
        .arg(&dir)
        .output()
        .expect("python3 runs");
    assert!(
        o.status.success(),
        "{} (.ci/test-deps installs NumPy and pandas): {}",
        script.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    dir
}

/// The swim's truth: for each frame, each bodypart's metres or None where the file has a gap.
struct Truth {
    time_s: Vec<f64>,
    points: Vec<Vec<Option<[f64; 2]>>>,
    /// Missing from the file (NaN), as opposed to of low likelihood.
    missing: Vec<Vec<bool>>,
}

fn truth(dir: &Path) -> Truth {
    let text = std::fs::read_to_string(dir.join("truth.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let mut t = Truth {
        time_s: vec![],
        points: vec![],
        missing: vec![],
    };
    for line in lines {
        let c: Vec<&str> = line.split(',').collect();
        let num = |n: &str| c[col(n)].parse::<f64>().unwrap();
        t.time_s.push(num("time_s"));
        t.points.push(
            BODYPARTS
                .iter()
                .map(|b| {
                    let (x, y) = (num(&format!("{b}_x_m")), num(&format!("{b}_y_m")));
                    (!x.is_nan()).then_some([x, y])
                })
                .collect(),
        );
        t.missing.push(
            BODYPARTS
                .iter()
                .map(|b| num(&format!("{b}_missing")) == 1.0)
                .collect(),
        );
    }
    t
}

fn import(
    path: &Path,
    format: Option<Format>,
    options: &ReadOptions,
    fps: Option<f64>,
) -> (Format, Track) {
    let (f, raw) = formats::read(path, format, options).unwrap_or_else(|e| panic!("{e}"));
    let track = raw
        .to_tank(path, &ToTank::Scale { m_per_px: M_PER_PX }, fps)
        .unwrap_or_else(|e| panic!("{e}"));
    (f, track)
}

/// Compares one point of a track with the truth: positions within `tol_m`, gaps exactly where
/// `gap` puts them.
fn assert_point(
    track: &Track,
    k: usize,
    expect: impl Fn(usize) -> Option<[f64; 2]>,
    first_frame: i64,
    tol_m: f64,
) {
    for f in &track.frames {
        let i = (f.frame - first_frame) as usize;
        match (f.points_m[k], expect(i)) {
            (Some(p), Some(q)) => assert!(
                (p[0] - q[0]).abs() <= tol_m && (p[1] - q[1]).abs() <= tol_m,
                "frame {}: {p:?} against the truth {q:?}",
                f.frame
            ),
            (None, None) => {}
            (p, q) => panic!("frame {}: {p:?} where the truth is {q:?}", f.frame),
        }
    }
}

#[test]
fn every_format_comes_back_to_the_same_metres_and_gaps() {
    let dir = tracker_files("tracks-formats");
    let t = truth(&dir);
    let n = t.time_s.len();
    let options = ReadOptions::default();

    // DeepLabCut: all five points, the low likelihoods gaps too.
    let (f, dlc) = import(&dir.join("dlc.csv"), None, &options, Some(30.0));
    assert_eq!(f, Format::Dlc);
    assert_eq!(dlc.point_names, BODYPARTS);
    assert_eq!(dlc.frames.len(), n);
    for k in 0..5 {
        assert_point(&dlc, k, |i| t.points[i][k], 0, 1e-9);
    }
    for (f, tt) in dlc.frames.iter().zip(&t.time_s) {
        assert!((f.time_s - tt).abs() < 1e-12);
    }
    // With every likelihood accepted, only the missing ones are gaps.
    let all = ReadOptions {
        min_likelihood: 0.0,
        ..ReadOptions::default()
    };
    let (_, dlc0) = import(&dir.join("dlc.csv"), None, &all, Some(30.0));
    let gaps: usize = dlc0
        .frames
        .iter()
        .flat_map(|f| &f.points_m)
        .filter(|p| p.is_none())
        .count();
    let missing: usize = t.missing.iter().flatten().filter(|m| **m).count();
    assert_eq!(gaps, missing);

    // DeepLabCut's multi-animal CSV: the animal tracked the most (fish1) by default, fish2 when
    // asked for, only the points asked for, in the order asked.
    let (_, multi) = import(&dir.join("dlc_multi.csv"), None, &options, Some(30.0));
    assert_eq!(multi.point_names, BODYPARTS);
    for k in 0..5 {
        assert_point(&multi, k, |i| t.points[i][k], 0, 1e-9);
    }
    let fish2 = ReadOptions {
        individual: Choice::Named("fish2".into()),
        points: vec!["tailtip".into(), "snout".into()],
        ..ReadOptions::default()
    };
    let (_, two) = import(&dir.join("dlc_multi.csv"), None, &fish2, Some(30.0));
    assert_eq!(two.point_names, ["tailtip", "snout"]);
    assert_point(
        &two,
        1,
        |i| {
            (i < n / 2)
                .then_some(())
                .and(t.points[i][0])
                .map(|p| [p[0], p[1] - 0.3])
        },
        0,
        1e-9,
    );

    // TRex: the head (the snout) in cm at cm_per_pixel 0.1, its frames from 17, its own times;
    // a missing frame (inf, missing = 1) a gap.
    let (f, trex) = import(&dir.join("trex_id0.csv"), None, &options, None);
    assert_eq!(f, Format::Trex);
    assert_eq!(trex.point_names, ["head"]);
    assert_eq!(trex.frames[0].frame, 17);
    assert!((trex.frames[0].time_s - 17.0 / 30.0).abs() < 1e-12);
    // TRex's centimetres are taken as they are: 0.1 cm a pixel is 1 mm a pixel, as --scale.
    assert_point(&trex, 0, |i| kept(&t, &dir, i, 0), 17, 1e-9);

    // idtracker.ai: the body's middle (body2) of animal 1 (the most identified), to the 1 µm
    // its %.3f pixels keep; times from its `seconds`, or from attributes.json without them.
    let (f, id) = import(
        &dir.join("idtracker_trajectories.csv"),
        None,
        &options,
        None,
    );
    assert_eq!(f, Format::Idtracker);
    assert_point(&id, 0, |i| kept(&t, &dir, i, 2), 0, 1e-6);
    assert!(
        id.frames
            .iter()
            .zip(&t.time_s)
            .all(|(f, tt)| (f.time_s - tt).abs() <= 5e-4)
    );
    let (_, untimed) = import(
        &dir.join("idtracker_untimed/trajectories.csv"),
        None,
        &options,
        None,
    );
    assert!(
        untimed
            .frames
            .iter()
            .zip(&t.time_s)
            .all(|(f, tt)| (f.time_s - tt).abs() < 1e-12)
    );

    // TRex's NPZ, plain and compressed: the same track as its CSV.
    let (_, trex_csv) = import(&dir.join("trex_id0.csv"), None, &options, None);
    for name in ["trex_id0.npz", "trex_id0_compressed.npz"] {
        let (f, npz) = import(&dir.join(name), None, &options, None);
        assert_eq!(f, Format::TrexNpz, "{name}");
        assert_eq!(npz, trex_csv, "{name}");
    }

    // idtracker.ai's HDF5: the same animal as its CSV, at the file's frames_per_second.
    let (f, h5) = import(&dir.join("idtracker_trajectories.h5"), None, &options, None);
    assert_eq!(f, Format::IdtrackerH5);
    assert_eq!(h5.frames.len(), n);
    assert_point(&h5, 0, |i| kept(&t, &dir, i, 2), 0, 1e-9);
    assert!(
        h5.frames
            .iter()
            .zip(&t.time_s)
            .all(|(f, tt)| (f.time_s - tt).abs() < 1e-12)
    );

    // SLEAP's analysis HDF5, in its MATLAB (transposed) layout and untransposed, and as
    // sleap-io's own writer writes it in both its presets (the `standard` one is (frames,
    // tracks, nodes, 2), whose shape with two tracks also fits SLEAP's transposed layout: its
    // `dims` attribute tells them apart): every node of the track seen the most, NaN gaps only
    // (SLEAP's scores are not a cut-off); and the other track when asked for.
    for name in [
        "sleap.analysis.h5",
        "sleap_untransposed.analysis.h5",
        "sleap_io_matlab.analysis.h5",
        "sleap_io_standard.analysis.h5",
    ] {
        let (f, sleap) = import(&dir.join(name), None, &options, Some(30.0));
        assert_eq!(f, Format::Sleap, "{name}");
        assert_eq!(sleap.point_names, BODYPARTS);
        for k in 0..5 {
            assert_point(&sleap, k, |i| kept(&t, &dir, i, k), 0, 1e-9);
        }
        let second = ReadOptions {
            individual: Choice::Named("track_1".into()),
            ..ReadOptions::default()
        };
        let (_, other) = import(&dir.join(name), None, &second, Some(30.0));
        assert_point(
            &other,
            0,
            |i| {
                (i < n / 2 && !t.missing[i][0])
                    .then_some(())
                    .and(t.points[i][0])
                    .map(|p| [p[0], p[1] - 0.3])
            },
            0,
            1e-9,
        );
    }

    // A lab's own marker CSV: no header, five points, at --fps.
    let (f, markers) = import(&dir.join("markers.csv"), None, &options, Some(30.0));
    assert_eq!(f, Format::Markers);
    assert_eq!(markers.point_names.len(), 5);
    for k in 0..5 {
        assert_point(&markers, k, |i| kept(&t, &dir, i, k), 0, 1e-7);
    }
}

/// The true position of point `k` at frame `i` in a format without likelihoods: a gap only
/// where the file has none, the low-likelihood points kept.
fn kept(t: &Truth, dir: &Path, i: usize, k: usize) -> Option<[f64; 2]> {
    if t.missing[i][k] {
        None
    } else {
        t.points[i][k].or_else(|| low_likelihood_truth(dir, i, k))
    }
}

/// The true position of a point the truth marks as a gap only for its low likelihood (a
/// format without likelihoods keeps it).
fn low_likelihood_truth(dir: &Path, frame: usize, part: usize) -> Option<[f64; 2]> {
    let (_, all) = import(
        &dir.join("dlc.csv"),
        None,
        &ReadOptions {
            min_likelihood: 0.0,
            ..ReadOptions::default()
        },
        Some(30.0),
    );
    all.frames[frame].points_m[part]
}

#[test]
fn the_command_writes_the_track_and_robofish_reads_it_back() {
    let dir = tracker_files("tracks-cli");
    let out = dir.join("track.csv");
    let o = robofish_in(
        &dir,
        &[
            "track",
            "import",
            "dlc_multi.csv",
            "--scale",
            "0.001",
            "--fps",
            "30",
            "--out",
            "track.csv",
        ],
    );
    let text = output_text(&o);
    assert!(o.status.success(), "{text}");
    assert!(
        text.contains("(dlc): 90 frames over 2.97 s (30.00 frames a second), frames 0 to 89"),
        "{text}"
    );
    assert!(
        text.contains(
            "individual fish1: tracked the most (447 against 223) (also in the file: fish2; \
             --individual chooses)"
        ),
        "{text}"
    );
    assert!(text.contains("snout 98.9 %"), "{text}");
    let written = std::fs::read_to_string(&out).unwrap();
    assert!(
        written.starts_with("frame,time_s,snout_x_m,snout_y_m,body1_x_m,"),
        "{written}"
    );
    // A gap is empty, never a zero.
    let row5: Vec<&str> = written.lines().nth(6).unwrap().split(',').collect();
    assert_eq!((row5[4], row5[5]), ("", ""), "{written}");

    // robofish's own track reads back to the same track.
    let (f, back) = import(&out, None, &ReadOptions::default(), None);
    assert_eq!(f, Format::Robofish);
    let (_, direct) = import(
        &dir.join("dlc_multi.csv"),
        None,
        &ReadOptions::default(),
        Some(30.0),
    );
    assert_eq!(back.point_names, direct.point_names);
    for (a, b) in back.frames.iter().zip(&direct.frames) {
        assert_eq!(a.frame, b.frame);
        for (p, q) in a.points_m.iter().zip(&b.points_m) {
            match (p, q) {
                (Some(p), Some(q)) => {
                    assert!((p[0] - q[0]).abs() < 1e-6 && (p[1] - q[1]).abs() < 1e-6)
                }
                (None, None) => {}
                _ => panic!("frame {}: {p:?} against {q:?}", a.frame),
            }
        }
    }

    // It never writes over a file unless told to.
    let again = robofish_in(
        &dir,
        &[
            "track",
            "import",
            "dlc.csv",
            "--scale",
            "0.001",
            "--fps",
            "30",
            "--out",
            "track.csv",
        ],
    );
    assert_eq!(again.status.code(), Some(2), "{}", output_text(&again));
    assert!(output_text(&again).contains("a file is already there (--force replaces it)"));
}

#[test]
fn through_the_tanks_calibration_pixels_land_in_the_tanks_frame() {
    // A tank file whose calibration is 1 mm a pixel, the image's y turned up, the origin moved
    // to (0.1, 1.5) m: the truth lands there, shifted.
    let dir = tracker_files("tracks-tank");
    let tank = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/tracks/tank-1mm.toml");
    let tank = tank.to_str().unwrap();
    let t = truth(&dir);
    let o = robofish_in(
        &dir,
        &[
            "track", "import", "dlc.csv", "--tank", tank, "--fps", "30", "--out", "t.csv",
        ],
    );
    assert!(o.status.success(), "{}", output_text(&o));
    let (_, track) = import(&dir.join("t.csv"), None, &ReadOptions::default(), None);
    for k in 0..5 {
        assert_point(
            &track,
            k,
            |i| t.points[i][k].map(|p| [p[0] + 0.1, p[1] + 1.5]),
            0,
            1e-6,
        );
    }
    // TRex's centimetres go through it only with the cm_per_pixel TRex used.
    let e = refused(&dir, &["trex_id0.csv", "--tank", tank]);
    assert!(
        e.contains("needs the cm_per_pixel TRex used: give --cm-per-pixel"),
        "{e}"
    );
    let o = robofish_in(
        &dir,
        &[
            "track",
            "import",
            "trex_id0.csv",
            "--tank",
            tank,
            "--cm-per-pixel",
            "0.1",
            "--out",
            "t2.csv",
        ],
    );
    assert!(o.status.success(), "{}", output_text(&o));
    let (_, trex) = import(&dir.join("t2.csv"), None, &ReadOptions::default(), None);
    assert_point(
        &trex,
        0,
        |i| {
            if t.missing[i][0] {
                None
            } else {
                t.points[i][0].map(|p| [p[0] + 0.1, p[1] + 1.5])
            }
        },
        17,
        1e-6,
    );
    // --height without a tank file is refused by the command line.
    let o = robofish_in(
        &dir,
        &[
            "track", "import", "dlc.csv", "--height", "0.1", "--scale", "0.001", "--out", "t3.csv",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
}

/// Runs `track import` and returns its exit code and message.
fn refused(dir: &Path, args: &[&str]) -> String {
    let mut all = vec!["track", "import"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--out", "out.csv"]);
    let o = robofish_in(dir, &all);
    let text = output_text(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {text}");
    assert!(!text.contains("panicked"), "{text}");
    assert!(!dir.join("out.csv").exists(), "{args:?} wrote a track");
    text
}

#[test]
fn broken_files_and_flags_are_errors_naming_the_file_line_and_field() {
    let dir = tracker_files("tracks-broken");
    let dlc = std::fs::read_to_string(dir.join("dlc.csv")).unwrap();
    let write = |name: &str, text: &str| std::fs::write(dir.join(name), text).unwrap();

    // A file cut off in the middle of a row.
    write("cut.csv", &dlc[..dlc.len() - 40]);
    let e = refused(&dir, &["cut.csv", "--scale", "0.001", "--fps", "30"]);
    assert!(
        e.contains("cut.csv:93:") && e.contains("a row cut short"),
        "{e}"
    );

    // A header that lies about its columns: one bodypart's columns dropped from the header.
    let mut lines: Vec<String> = dlc.lines().map(str::to_string).collect();
    for l in &mut lines[..3] {
        let cells: Vec<&str> = l.split(',').collect();
        *l = cells[..cells.len() - 3].join(",");
    }
    write("lies.csv", &(lines.join("\n") + "\n"));
    let e = refused(&dir, &["lies.csv", "--scale", "0.001", "--fps", "30"]);
    assert!(
        e.contains("lies.csv:4:") && e.contains("where the header (line 1) has 13 columns"),
        "{e}"
    );

    // A likelihood above 1.
    let mut rows: Vec<String> = dlc.lines().map(str::to_string).collect();
    let mut cells: Vec<String> = rows[10].split(',').map(str::to_string).collect();
    cells[6] = "1.5".into();
    rows[10] = cells.join(",");
    write("likely.csv", &(rows.join("\n") + "\n"));
    let e = refused(&dir, &["likely.csv", "--scale", "0.001", "--fps", "30"]);
    assert!(
        e.contains("likely.csv:11: body1 likelihood: 1.5: a likelihood is from 0 to 1"),
        "{e}"
    );

    // A value that is not a number.
    let mut rows: Vec<String> = dlc.lines().map(str::to_string).collect();
    let mut cells: Vec<String> = rows[20].split(',').map(str::to_string).collect();
    cells[1] = "12.5px".into();
    rows[20] = cells.join(",");
    write("word.csv", &(rows.join("\n") + "\n"));
    let e = refused(&dir, &["word.csv", "--scale", "0.001", "--fps", "30"]);
    assert!(
        e.contains("word.csv:21: snout x: `12.5px` is not a number"),
        "{e}"
    );

    // A frame rate of 0: given, or in idtracker.ai's attributes.json.
    let e = refused(&dir, &["dlc.csv", "--scale", "0.001", "--fps", "0"]);
    assert!(
        e.contains("--fps 0: a frame rate is from 0.01 to 10000 frames a second"),
        "{e}"
    );
    std::fs::write(
        dir.join("idtracker_untimed/attributes.json"),
        r#"{"frames_per_second": 0}"#,
    )
    .unwrap();
    let e = refused(
        &dir,
        &["idtracker_untimed/trajectories.csv", "--scale", "0.001"],
    );
    assert!(
        e.contains(
            "attributes.json: frames_per_second: 0: a frame rate is from 0.01 to 10000 frames a \
             second"
        ),
        "{e}"
    );

    // No times and no rate; pixels and no scale; an individual or a point not in the file.
    let e = refused(&dir, &["dlc.csv", "--scale", "0.001"]);
    assert!(
        e.contains("dlc.csv: the file gives no times and no frame rate: give --fps"),
        "{e}"
    );
    let e = refused(&dir, &["dlc.csv", "--fps", "30"]);
    assert!(
        e.contains("give the tank's calibration (--tank tank.toml) or a scale"),
        "{e}"
    );
    let e = refused(
        &dir,
        &[
            "dlc_multi.csv",
            "--scale",
            "0.001",
            "--fps",
            "30",
            "--individual",
            "fish9",
        ],
    );
    assert!(
        e.contains("--individual fish9: the file holds fish1, fish2"),
        "{e}"
    );
    let e = refused(
        &dir,
        &[
            "dlc.csv",
            "--scale",
            "0.001",
            "--fps",
            "30",
            "--points",
            "snout,fin",
        ],
    );
    assert!(
        e.contains("--points: no point `fin`; the file has snout, body1, body2, peduncle, tailtip"),
        "{e}"
    );
    let e = refused(&dir, &["dlc.csv", "--scale", "2", "--fps", "30"]);
    assert!(
        e.contains("--scale 2: metres a pixel, from 1e-9 to under 1"),
        "{e}"
    );
    let e = refused(
        &dir,
        &[
            "dlc.csv",
            "--scale",
            "0.001",
            "--fps",
            "30",
            "--min-likelihood",
            "1.2",
        ],
    );
    assert!(
        e.contains("--min-likelihood 1.2: a likelihood is from 0 to 1"),
        "{e}"
    );

    // Empty, only a header, binary, not a format robofish knows, a directory, a device, a FIFO.
    write("empty.csv", "");
    assert!(refused(&dir, &["empty.csv", "--scale", "0.001"]).contains("empty.csv: it is empty"));
    write("header.csv", "seconds,x1,y1\n");
    assert!(
        refused(&dir, &["header.csv", "--scale", "0.001"])
            .contains("header.csv: it has a header but no frames")
    );
    std::fs::write(dir.join("binary.csv"), [0u8, 159, 146, 150, 255, 10, 1, 2]).unwrap();
    let e = refused(
        &dir,
        &["binary.csv", "--scale", "0.001", "--format", "markers"],
    );
    assert!(
        e.contains("binary.csv:1: it is not text (invalid UTF-8)"),
        "{e}"
    );
    write("other.csv", "when,where\n1,2\n");
    let e = refused(&dir, &["other.csv", "--scale", "0.001"]);
    assert!(
        e.contains("other.csv:1: `when,where` is not a header robofish knows")
            && e.contains("give --format"),
        "{e}"
    );
    let e = refused(&dir, &["idtracker_untimed", "--scale", "0.001"]);
    assert!(e.contains("it is a directory"), "{e}");
    let e = refused(&dir, &["/dev/zero", "--scale", "0.001"]);
    assert!(e.contains("/dev/zero: it is not a regular file"), "{e}");
    let fifo = dir.join("fifo.csv");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let e = refused(&dir, &["fifo.csv", "--scale", "0.001"]);
    assert!(e.contains("fifo.csv: it is not a regular file"), "{e}");
    // Containers: an HDF5 file without the dataset, one cut short, an NPZ without `frame`, one
    // cut short.
    let e = refused(
        &dir,
        &["sleap_no_tracks.h5", "--scale", "0.001", "--fps", "30"],
    );
    assert!(
        e.contains("neither SLEAP's analysis export")
            && e.contains("it holds node_names, track_occupancy"),
        "{e}"
    );
    let e = refused(
        &dir,
        &[
            "sleap_no_tracks.h5",
            "--format",
            "sleap",
            "--scale",
            "0.001",
            "--fps",
            "30",
        ],
    );
    assert!(
        e.contains("sleap_no_tracks.h5: dataset `tracks`: not in the file"),
        "{e}"
    );
    let h5 = std::fs::read(dir.join("sleap.analysis.h5")).unwrap();
    for cut in [100, 3000, h5.len() / 2] {
        std::fs::write(dir.join("cut.h5"), &h5[..cut]).unwrap();
        let e = refused(&dir, &["cut.h5", "--scale", "0.001", "--fps", "30"]);
        assert!(e.contains("cut.h5: "), "{e}");
    }
    let e = refused(&dir, &["trex_no_frame.npz", "--scale", "0.001"]);
    assert!(
        e.contains("trex_no_frame.npz: no `frame` array") && e.contains("this one holds X, Y"),
        "{e}"
    );
    let npz = std::fs::read(dir.join("trex_id0.npz")).unwrap();
    std::fs::write(dir.join("cut.npz"), &npz[..npz.len() / 2]).unwrap();
    let e = refused(&dir, &["cut.npz", "--scale", "0.001"]);
    assert!(e.contains("cut.npz: not an NPZ archive NumPy reads"), "{e}");

    // The wrong format forced on a file.
    let e = refused(&dir, &["dlc.csv", "--scale", "0.001", "--format", "trex"]);
    assert!(
        e.contains("dlc.csv:1: frame: TRex's CSV starts with a `frame` column"),
        "{e}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Whatever a marker CSV holds (numbers, gaps, ragged rows, stray text), reading it never
    /// panics, and what it accepts comes back to the same metres with the gaps where they were.
    #[test]
    fn a_marker_csv_reads_back_its_points_and_gaps(
        rows in prop::collection::vec(prop::collection::vec(prop::option::of(-5000.0f64..5000.0), 6), 1..40),
        garbage in prop::option::of((0usize..40, 0usize..6, "[a-z,\"]{1,4}")),
    ) {
        let mut text = String::new();
        for (i, r) in rows.iter().enumerate() {
            let cells: Vec<String> = r.iter().enumerate().map(|(j, c)| match (&garbage, c) {
                (Some((gi, gj, g)), _) if *gi == i && *gj == j => g.clone(),
                (_, Some(v)) => format!("{v}"),
                (_, None) => if (i + j) % 2 == 0 { String::new() } else { "nan".into() },
            }).collect();
            text.push_str(&cells.join(","));
            text.push('\n');
        }
        let path = Path::new("prop.csv");
        let read = formats::markers::read(path, text.as_bytes(), &ReadOptions::default());
        let garbled = garbage.as_ref().is_some_and(|(gi, _, _)| *gi < rows.len());
        match read {
            Ok(raw) => {
                prop_assume!(!garbled);
                let track = raw.to_tank(path, &ToTank::Scale { m_per_px: 0.001 }, Some(30.0)).unwrap();
                for (f, r) in track.frames.iter().zip(&rows) {
                    for k in 0..3 {
                        let want = r[2 * k].zip(r[2 * k + 1]).map(|(x, y)| [x * 0.001, -y * 0.001]);
                        prop_assert_eq!(f.points_m[k], want);
                    }
                }
            }
            Err(e) => {
                prop_assert!(garbled, "{}", e);
                prop_assert!(e.to_string().starts_with("prop.csv:"), "{}", e);
            }
        }
    }
}

#[test]
fn kinematics_of_an_imported_track_gives_the_swims_wave() {
    // The swim written as DeepLabCut writes it: 1.5 Hz, 0.9 m, 0.2 m/s, its envelope
    // 0.02 m + 0.1 s^2 (a nose that moves too, which c1 x + c2 x^2 leaves as residual).
    let dir = tracker_files("tracks-kinematics");
    let o = robofish_in(
        &dir,
        &[
            "kinematics",
            "dlc.csv",
            "--scale",
            "0.001",
            "--fps",
            "30",
            "--out",
            "k.csv",
        ],
    );
    let text = output_text(&o);
    assert!(o.status.success(), "{text}");
    for want in [
        "tail-beat frequency          1.5000 Hz",
        "speed                        0.2000 m/s",
        "wavelength                   0.9000 m",
        "note: 5 frame(s) with a point missing left out",
    ] {
        assert!(text.contains(want), "{want:?} not in\n{text}");
    }
    let tail_row: Vec<&str> = text
        .lines()
        .find(|l| l.trim_start().starts_with("tailtip "))
        .unwrap()
        .split_whitespace()
        .collect();
    assert_eq!(&tail_row[..3], ["tailtip", "0.740", "0.0748"], "{text}");
    let csv = std::fs::read_to_string(dir.join("k.csv")).unwrap();
    let f: f64 = csv
        .lines()
        .find_map(|l| l.strip_prefix("tail-beat frequency,"))
        .and_then(|v| v.split(',').next())
        .and_then(|v| v.parse().ok())
        .unwrap();
    assert!(
        csv.starts_with("figure,value,commanded,simulator,unit\n") && (f - 1.5).abs() < 1e-6,
        "{csv}"
    );
    // One point a frame is a path, not a body wave.
    let o = robofish_in(&dir, &["kinematics", "trex_id0.csv"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        output_text(&o).contains("the body wave needs three or more"),
        "{}",
        output_text(&o)
    );
    let o = robofish_in(
        &dir,
        &[
            "kinematics",
            "dlc.csv",
            "--scale",
            "0.001",
            "--fps",
            "30",
            "--window",
            "2,1",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        output_text(&o).contains("--window 2,1: two times in seconds"),
        "{}",
        output_text(&o)
    );
}

/// What a tracker's own tools read from one of its real files (tests/tracks/read_real_files.py):
/// a row a frame, the frame number then each point's x and y, NaN for a gap.
fn read_by_its_tracker(dir: &Path, name: &str) -> Vec<(i64, Vec<Option<[f64; 2]>>)> {
    let text = std::fs::read_to_string(dir.join(name)).unwrap();
    text.lines()
        .map(|line| {
            let v: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
            let points = v[1..]
                .chunks(2)
                .map(|p| (!p[0].is_nan() && !p[1].is_nan()).then_some([p[0], p[1]]))
                .collect();
            (v[0] as i64, points)
        })
        .collect()
}

#[test]
fn the_trackers_real_files_read_as_their_own_tools_read_them() {
    // Files from TRex's, SLEAP's and DeepLabCut's own repositories (tests/tracks/real/SOURCES.md)
    // against what pandas, NumPy, sleap-io and SLEAP's documented reading make of them: every
    // frame, every point within 1 um on the floor (at 1 mm a pixel, 1 cm a TRex centimetre;
    // sleap-io itself rounds positions to 32-bit floats, a few nm), the gaps exactly.
    let real = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/tracks/real");
    let dir = temp_dir("tracks-real");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/tracks/read_real_files.py");
    let o = Command::new("python3")
        .arg(&script)
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{} (.ci/test-deps installs pandas, h5py and sleap-io): {}",
        script.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    let track_n = |n: &str| ReadOptions {
        individual: Choice::Named(n.into()),
        ..ReadOptions::default()
    };
    let cases = [
        (
            "trex_test_fish0.csv",
            Format::Trex,
            ReadOptions::default(),
            "trex_test_fish0.csv",
        ),
        (
            "trex_test_fish0.npz",
            Format::TrexNpz,
            ReadOptions::default(),
            "trex_test_fish0.npz",
        ),
        (
            "sleap_small_robot_3_frame.analysis.h5",
            Format::Sleap,
            ReadOptions::default(),
            "sleap_small_robot_3_frame.track0.csv",
        ),
        (
            "sleap_predictions.analysis.h5",
            Format::Sleap,
            track_n("track_0"),
            "sleap_predictions.track0.csv",
        ),
        (
            "sleap_predictions.analysis.h5",
            Format::Sleap,
            track_n("track_1"),
            "sleap_predictions.track1.csv",
        ),
    ];
    for (file, format, options, expected) in cases {
        let (f, raw) = formats::read(&real.join(file), None, &options)
            .unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(f, format, "{file}");
        let want = read_by_its_tracker(&dir, expected);
        // 1 um in the file's units: TRex's centimetres, SLEAP's pixels at 1 mm.
        let tol = match raw.units {
            robofish::tracks::SourceUnits::Centimetres => 1e-4,
            _ => 1e-6 / M_PER_PX,
        };
        assert_eq!(raw.frames.len(), want.len(), "{file}: frames");
        let mut points = 0;
        let mut gaps = 0;
        for (got, (frame, expect)) in raw.frames.iter().zip(&want) {
            assert_eq!(got.frame, *frame, "{file}");
            assert_eq!(got.points.len(), expect.len(), "{file} frame {frame}");
            for (k, (g, e)) in got.points.iter().zip(expect).enumerate() {
                match (g, e) {
                    (Some(g), Some(e)) => {
                        points += 1;
                        assert!(
                            (g[0] - e[0]).abs() <= tol && (g[1] - e[1]).abs() <= tol,
                            "{file} frame {frame} point {k}: {g:?} against {e:?}"
                        );
                    }
                    (None, None) => gaps += 1,
                    _ => panic!("{file} frame {frame} point {k}: {g:?} against {e:?}"),
                }
            }
        }
        println!("{file} ({expected}): {points} points and {gaps} gaps as its tracker reads them");
        assert!(points > 0, "{file}");
    }
    // TRex's positions are in the unit its header names.
    let (_, trex) = formats::read(
        &real.join("trex_test_fish0.csv"),
        None,
        &ReadOptions::default(),
    )
    .unwrap();
    assert_eq!(trex.units, robofish::tracks::SourceUnits::Centimetres);
    // DeepLabCut's labelled frames and its pandas HDF5: refused, saying what they are and the
    // way out (copied beside the test's own files: the command runs where it may write).
    for name in [
        "dlc_CollectedData_Pranav.csv",
        "dlc_CollectedData_Pranav.h5",
    ] {
        std::fs::copy(real.join(name), dir.join(name)).unwrap();
    }
    let e = refused(&dir, &["dlc_CollectedData_Pranav.csv", "--scale", "0.001"]);
    assert!(
        e.contains("labelled frames") && e.contains("analyze_videos"),
        "{e}"
    );
    let e = refused(&dir, &["dlc_CollectedData_Pranav.h5", "--scale", "0.001"]);
    assert!(
        e.contains("df_with_missing/table") && e.contains("to_csv") && e.contains("analyze_videos"),
        "{e}"
    );
}
