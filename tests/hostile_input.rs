//! Hostile input, third round: the camera's frames, the trackers' files, kinematics, identify and
//! the files every command reads and writes, tried on the real binary as a careless user or
//! script would. Each case gets a clear message naming the file, field and value (exit 2),
//! never a crash, an abort, a destroyed input or a result file of NaN.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;
use common::{output_text, refused, robofish_in, stderr, temp_dir};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

const TANK_1MM: &str = include_str!("tracks/tank-1mm.toml");

/// The 1 mm a pixel tank with a lens, calibrated through it: a camera 1.5 m straight above
/// (1.5, 1.0) m, its distortion taken out of every pixel before the homography.
fn lens_tank() -> String {
    let lens = TANK_1MM.replace(
        "[camera]\nheight_m = 2.0",
        "[camera]\nfx_px = 1500\nfy_px = 1500\ncx_px = 960\ncy_px = 540\nk1 = -0.1\nk2 = 0.01",
    );
    let at = lens.find("homography").unwrap();
    let end = lens[at..].find('\n').unwrap() + at;
    format!(
        "{}homography = [[1.5, 0.0, 1.5], [0.0, -1.5, 1.0], [0.0, 0.0, 1.0]]\nnormalised = true{}",
        &lens[..at],
        &lens[end..]
    )
}

/// A grey PNG of `w` x `h`.
fn png(path: &Path, w: u32, h: u32) {
    image::GrayImage::from_pixel(w, h, image::Luma([128u8]))
        .save(path)
        .unwrap();
}

/// A PNG whose header declares `w` x `h` and whose data is a few bytes: what a decoder would
/// allocate for is in the header alone.
fn png_declaring(path: &Path, w: u32, h: u32) {
    let crc = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);
    let chunk = |kind: &[u8], data: &[u8]| {
        let mut out = (data.len() as u32).to_be_bytes().to_vec();
        out.extend_from_slice(kind);
        out.extend_from_slice(data);
        let mut body = kind.to_vec();
        body.extend_from_slice(data);
        out.extend_from_slice(&crc.checksum(&body).to_be_bytes());
        out
    };
    let mut ihdr = w.to_be_bytes().to_vec();
    ihdr.extend_from_slice(&h.to_be_bytes());
    ihdr.extend_from_slice(&[8, 0, 0, 0, 0]); // 8-bit grey
    let mut bytes = b"\x89PNG\r\n\x1a\n".to_vec();
    bytes.extend(chunk(b"IHDR", &ihdr));
    bytes.extend(chunk(
        b"IDAT",
        &[0x78, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01],
    ));
    bytes.extend(chunk(b"IEND", &[]));
    std::fs::write(path, bytes).unwrap();
}

#[test]
fn frames_the_detector_cannot_take_are_refused_before_it_sees_them() {
    // Cause 1: a frame under 3 pixels a side crashed the AprilTag library, one of 32768 or
    // more aborted it, and a small PNG declaring 20000 x 20000 took 4.3 GB before it was
    // refused.
    let dir = temp_dir("hostile-frames");
    std::fs::write(dir.join("tank.toml"), TANK_1MM).unwrap();
    let sizes: &[(&str, u32, u32, bool)] = &[
        ("1x1", 1, 1, false),
        ("2x2", 2, 2, false),
        ("1000x2", 1000, 2, false),
        ("40000x100", 40_000, 100, false),
        ("16777216x1", 16_777_216, 1, true),
        ("20000x20000", 20_000, 20_000, true),
    ];
    for &(name, w, h, declared_only) in sizes {
        let folder = dir.join(name);
        std::fs::create_dir_all(&folder).unwrap();
        let image = folder.join("frame_0001.png");
        if declared_only {
            png_declaring(&image, w, h);
        } else {
            png(&image, w, h);
        }
        let size = format!("{w}x{h} px");
        let o = robofish_in(
            &dir,
            &[
                "camera",
                "calibrate",
                "--tank",
                "tank.toml",
                "--from",
                s(&image),
                "--dry-run",
            ],
        );
        refused(&o, &format!("calibrate {name}"), &size);
        assert!(stderr(&o).contains("frame_0001.png"), "{}", stderr(&o));
        let o = robofish_in(
            &dir,
            &[
                "camera",
                "track",
                s(&folder),
                "--fps",
                "30",
                "--tank",
                "tank.toml",
                "--out",
                "out.csv",
            ],
        );
        refused(&o, &format!("camera track {name}"), &size);
        assert!(!dir.join("out.csv").exists());
        let o = robofish_in(
            &dir,
            &[
                "sim",
                "--no-record",
                "--camera",
                s(&folder),
                "--camera-fps",
                "30",
                "--tank",
                "tank.toml",
            ],
        );
        refused(&o, &format!("sim --camera {name}"), &size);
        assert!(
            stderr(&o).contains("16 to 16384 px a side"),
            "{}",
            stderr(&o)
        );
    }
    // A later frame of the folder declaring a huge size is refused unread, by name.
    let mixed = dir.join("mixed");
    std::fs::create_dir_all(&mixed).unwrap();
    png(&mixed.join("frame_0001.png"), 1920, 1080);
    png_declaring(&mixed.join("frame_0002.png"), 20_000, 20_000);
    let o = robofish_in(
        &dir,
        &[
            "camera",
            "track",
            s(&mixed),
            "--fps",
            "30",
            "--tank",
            "tank.toml",
            "--out",
            "m.csv",
        ],
    );
    refused(&o, "a huge second frame", "frame_0002.png");
    let _ = std::fs::remove_dir_all(dir);
}

/// A file with `text`, and a hard link and a symbolic link to it.
fn with_links(dir: &Path, name: &str, text: &[u8]) -> [PathBuf; 4] {
    let file = dir.join(name);
    std::fs::write(&file, text).unwrap();
    let hard = dir.join(format!("hard-{name}"));
    let soft = dir.join(format!("soft-{name}"));
    let _ = std::fs::remove_file(&hard);
    let _ = std::fs::remove_file(&soft);
    std::fs::hard_link(&file, &hard).unwrap();
    std::os::unix::fs::symlink(&file, &soft).unwrap();
    [file.clone(), dir.join(".").join(name), hard, soft]
}

/// A marker CSV of a fish swimming along x with a travelling wave, 1 px = 1 mm.
fn marker_csv(frames: usize) -> String {
    let mut out = String::new();
    for f in 0..frames {
        let t = f as f64 / 30.0;
        let cells: Vec<String> = (0..5)
            .flat_map(|p| {
                let s = 0.185 * p as f64;
                let lateral =
                    (0.02 + 0.1 * s * s) * (2.0 * std::f64::consts::PI * (s / 0.9 - 1.5 * t)).sin();
                let x = (0.8 + 0.2 * t - s) * 1000.0;
                let y = (0.6 - lateral) * 1000.0;
                [format!("{x:.4}"), format!("{y:.4}")]
            })
            .collect();
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}

#[test]
fn no_command_writes_over_a_file_it_reads_by_any_name_even_with_force() {
    // Causes 2 and 3: the check compared spellings only (`./v.mp4`), and kinematics had none.
    let dir = temp_dir("hostile-aliases");
    std::fs::write(dir.join("tank.toml"), TANK_1MM).unwrap();
    let video = with_links(&dir, "v.mp4", b"not really a video");
    let tank = with_links(&dir, "cal.toml", TANK_1MM.as_bytes());
    let markers = marker_csv(120);
    let track = with_links(&dir, "m.csv", markers.as_bytes());
    let fish = with_links(
        &dir,
        "fish.toml",
        include_bytes!("../profiles/fish-74cm.toml"),
    );
    // The fish file the profile names, beside it.
    std::fs::write(
        dir.join("fish-74cm.toml"),
        include_bytes!("../profiles/fish-74cm.toml"),
    )
    .unwrap();
    let profile = with_links(&dir, "turn.toml", include_bytes!("../profiles/turn.toml"));
    let words = |a: &[&str]| a.iter().map(|x| x.to_string()).collect::<Vec<String>>();
    // `camera track v.mp4 --tank cal.toml` writing `flag` to `out` (and the CSV elsewhere).
    let camera_track = |flag: &str, out: &Path| {
        let mut a = words(&["camera", "track", "v.mp4", "--tank", "cal.toml", "--force"]);
        if flag != "--out" {
            a.extend(words(&["--out", "x.csv"]));
        }
        a.extend(words(&[flag, s(out)]));
        a
    };
    // A command with `flag ALIAS --force` at its end.
    let onto = |command: &[&str], flag: &str, out: &Path| {
        let mut a = words(command);
        a.extend(words(&[flag, s(out), "--force"]));
        a
    };
    let mut cases: Vec<(Vec<String>, &PathBuf)> = vec![];
    for (victims, flag) in [
        (&video, "--out"),
        (&video, "--record"),
        (&tank, "--out"),
        (&tank, "--record"),
    ] {
        for alias in victims.iter() {
            cases.push((camera_track(flag, alias), &victims[0]));
        }
    }
    let scaled = ["--scale", "0.001", "--fps", "30"];
    for alias in &tank {
        cases.push((
            onto(
                &["track", "import", "m.csv", "--tank", "cal.toml"],
                "--out",
                alias,
            ),
            &tank[0],
        ));
    }
    for alias in &track {
        let import = [&["track", "import", "m.csv"][..], &scaled].concat();
        cases.push((onto(&import, "--out", alias), &track[0]));
        for flag in ["--out", "--svg", "--beats", "--record"] {
            let kinematics = [&["kinematics", "m.csv"][..], &scaled].concat();
            cases.push((onto(&kinematics, flag, alias), &track[0]));
        }
    }
    for alias in &fish {
        let sim = [
            "sim",
            "--headless",
            "--duration",
            "1",
            "--fish",
            "fish.toml",
        ];
        cases.push((onto(&sim, "--record", alias), &fish[0]));
        let plan = ["identify", "plan", "--fish", "fish.toml"];
        cases.push((onto(&plan, "--out", alias), &fish[0]));
    }
    for alias in &profile {
        cases.push((
            onto(&["play", "turn.toml", "--headless"], "--record", alias),
            &profile[0],
        ));
    }
    for (case, victim) in &cases {
        let before = std::fs::read(victim).unwrap();
        let refs: Vec<&str> = case.iter().map(String::as_str).collect();
        let o = robofish_in(&dir, &refs);
        refused(&o, &format!("{case:?}"), "which this command reads");
        assert_eq!(
            std::fs::read(victim).unwrap(),
            before,
            "{case:?} changed {}",
            victim.display()
        );
    }
    // An optimiser's or a study's results in a folder whose fish-optimized.toml is the fish read.
    let out = dir.join("opt");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::copy(&fish[0], out.join("fish-optimized.toml")).unwrap();
    let o = robofish_in(
        &dir,
        &[
            "optimize",
            "--fish",
            "opt/fish-optimized.toml",
            "--out",
            "opt",
            "--force",
            "--budget",
            "20",
        ],
    );
    refused(&o, "optimize onto its fish", "which this command reads");
    // A fit whose results would land on a run it fits (its report.json, its identify.rrd).
    std::fs::write(out.join("identify.rrd"), b"a run").unwrap();
    let o = robofish_in(
        &dir,
        &["identify", "opt/identify.rrd", "--out", "opt", "--force"],
    );
    refused(&o, "identify onto its run", "which this command reads");
    assert_eq!(std::fs::read(out.join("identify.rrd")).unwrap(), b"a run");
    // A study whose fish file is named as one of its results.
    std::fs::copy(&fish[0], out.join("summary.txt")).unwrap();
    let o = robofish_in(
        &dir,
        &[
            "study",
            "--fish",
            "opt/summary.txt",
            "--out",
            "opt",
            "--force",
        ],
    );
    refused(&o, "study onto its fish", "which this command reads");
    // Two outputs on one file: refused before either is written.
    let o = robofish_in(
        &dir,
        &[
            "kinematics",
            "m.csv",
            "--scale",
            "0.001",
            "--fps",
            "30",
            "--out",
            "x",
            "--svg",
            "./x",
        ],
    );
    refused(&o, "--out x --svg x", "also given as --out");
    assert!(
        !dir.join("x").exists(),
        "nothing is written when an output is refused"
    );
    // The calibration writes into its own tank file by design; --out may not be the image.
    png(&dir.join("frame.png"), 1920, 1080);
    let o = robofish_in(
        &dir,
        &[
            "camera",
            "calibrate",
            "--tank",
            "cal.toml",
            "--from",
            "frame.png",
            "--out",
            "frame.png",
        ],
    );
    refused(
        &o,
        "calibrate --out onto --from",
        "which this command reads",
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// `python3 -c CODE` in `dir`.
fn python(dir: &Path, code: &str) {
    let o = Command::new("python3")
        .current_dir(dir)
        .args(["-c", code])
        .output()
        .expect("python3 runs");
    assert!(
        o.status.success(),
        "python (.ci/test-deps installs NumPy and h5py): {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// robofish under an address-space limit of `mb` megabytes (a declared size believed would
/// abort it, or be killed, rather than refuse).
fn robofish_limited(dir: &Path, mb: u64, args: &[&str]) -> Output {
    let mut line = format!(
        "ulimit -v {} && exec '{}'",
        mb * 1024,
        env!("CARGO_BIN_EXE_robofish")
    );
    for a in args {
        line.push_str(&format!(" '{a}'"));
    }
    Command::new("sh")
        .current_dir(dir)
        .args(["-c", &line])
        .stdin(std::process::Stdio::null())
        .output()
        .unwrap()
}

#[test]
fn declared_sizes_are_believed_only_as_far_as_the_file_goes() {
    // Cause 4: a 5 MB NPZ inflating to 5 GB, and an HDF5 of 1.5 KB declaring 10^9 doubles,
    // were allocated before they were believed.
    let dir = temp_dir("hostile-declared");
    python(
        &dir,
        r#"
import zipfile, numpy as np, numpy.lib.format as fmt, h5py, io
def npy(a):
    b = io.BytesIO()
    np.save(b, a)
    return b.getvalue()
def header(n):
    b = io.BytesIO()
    fmt.write_array_header_1_0(b, {'descr': '<f8', 'fortran_order': False, 'shape': (n,)})
    return b.getvalue()
def bomb(path, declared, zeros):
    with zipfile.ZipFile(path, 'w', compression=zipfile.ZIP_DEFLATED, compresslevel=1) as z:
        for name in ('frame', 'time', 'Y'):
            z.writestr(name + '.npy', npy(np.arange(3.0)))
        with z.open('X.npy', 'w', force_zip64=True) as f:
            f.write(header(declared))
            block = bytes(1 << 24)
            for _ in range(zeros // len(block)):
                f.write(block)
# X.npy inflates to 640 MB: a header of 80 million doubles, and the zeros...
bomb('bomb.npz', 80_000_000, 640_000_000)
# ...or a header of 3 values followed by 400 MB the header does not declare.
bomb('bomb_tail.npz', 3, 400_000_000)
# A .npy whose header declares more values than its bytes hold.
with zipfile.ZipFile('liar.npz', 'w') as z:
    b = io.BytesIO()
    fmt.write_array_header_1_0(b, {'descr': '<f8', 'fortran_order': False, 'shape': (10**12,)})
    z.writestr('frame.npy', b.getvalue() + bytes(64))
    z.writestr('X.npy', b.getvalue() + bytes(64))
    z.writestr('Y.npy', b.getvalue() + bytes(64))
# SLEAP's and idtracker.ai's layouts declaring 10^9 doubles that are never written.
with h5py.File('sparse_sleap.h5', 'w') as f:
    f.create_dataset('tracks', shape=(1, 2, 5, 100_000_000), dtype='f8', chunks=(1, 2, 5, 1000))
    f.create_dataset('node_names', data=[np.bytes_(b) for b in 'abcde'])
with h5py.File('sparse_idtracker.h5', 'w') as f:
    f.create_dataset('trajectories', shape=(500_000_000, 1, 2), dtype='f8', chunks=(1000, 1, 2),
                     compression='gzip')
    f.attrs['frames_per_second'] = 30.0
"#,
    );
    let size = std::fs::metadata(dir.join("sparse_sleap.h5"))
        .unwrap()
        .len();
    assert!(size < 100_000, "the sparse file is small: {size} bytes");
    for (file, says) in [
        ("bomb.npz", "declares 80000000 values"),
        ("bomb_tail.npz", "more than its header declares"),
        ("liar.npz", "declares 1000000000000 values"),
        ("sparse_sleap.h5", "declares 1000000000 values"),
        ("sparse_idtracker.h5", "declares 1000000000 values"),
    ] {
        // 1.5 GB of address space: far more than a refusal needs, far less than the file asks.
        let o = robofish_limited(
            &dir,
            1500,
            &[
                "track", "import", file, "--scale", "0.001", "--fps", "30", "--out", "t.csv",
            ],
        );
        refused(&o, file, says);
        assert!(stderr(&o).contains(file), "{}", stderr(&o));
        assert!(!dir.join("t.csv").exists());
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn values_and_flags_that_overflow_are_refused_naming_where() {
    // Causes 5 and 7: 1e308 in a marker CSV panicked kinematics (nalgebra's SVD on NaN) and
    // went through a lens to NaN cells; subnormal scales and frame rates made NaN and inf.
    let dir = temp_dir("hostile-overflow");
    // The marker CSV with the first cell of line `line` (from 1) replaced by `value`.
    let with_cell = |line: usize, value: &str| -> String {
        marker_csv(120)
            .lines()
            .enumerate()
            .map(|(i, l)| {
                let mut c: Vec<String> = l.split(',').map(str::to_string).collect();
                if i + 1 == line {
                    c[0] = value.to_string();
                }
                c.join(",")
            })
            .collect::<Vec<_>>()
            .join("\n")
            + "\n"
    };
    std::fs::write(dir.join("big.csv"), with_cell(2, "1e308")).unwrap();
    std::fs::write(dir.join("far.csv"), with_cell(4, "900000000")).unwrap();
    std::fs::write(dir.join("ok.csv"), marker_csv(120)).unwrap();
    std::fs::write(dir.join("lens.toml"), lens_tank()).unwrap();
    let o = robofish_in(
        &dir,
        &["kinematics", "big.csv", "--scale", "0.001", "--fps", "30"],
    );
    refused(&o, "kinematics 1e308", "big.csv:2: p0 x: `1e308` is beyond");
    let o = robofish_in(
        &dir,
        &[
            "track",
            "import",
            "big.csv",
            "--tank",
            "lens.toml",
            "--fps",
            "30",
            "--out",
            "t.csv",
        ],
    );
    refused(&o, "import 1e308 through a lens", "big.csv:2");
    assert!(!dir.join("t.csv").exists());
    // Large but not absurd pixels through the lens land kilometres away: refused by frame.
    let o = robofish_in(
        &dir,
        &[
            "track",
            "import",
            "far.csv",
            "--tank",
            "lens.toml",
            "--fps",
            "30",
            "--out",
            "t.csv",
        ],
    );
    refused(&o, "import far through a lens", "frame 3: point `p0`");
    assert!(!dir.join("t.csv").exists());
    let cases: &[(&[&str], &str)] = &[
        (
            &[
                "kinematics",
                "ok.csv",
                "--scale",
                "0.001",
                "--fps",
                "30",
                "--body-length",
                "1e-300",
            ],
            "--body-length 1e-300: a body length in metres, from 0.001 to 100",
        ),
        (
            &[
                "kinematics",
                "ok.csv",
                "--scale",
                "0.001",
                "--fps",
                "30",
                "--wave-origin",
                "1e300",
            ],
            "--wave-origin 1e300",
        ),
        (
            &[
                "track", "import", "ok.csv", "--scale", "1e-320", "--fps", "30", "--out", "t.csv",
            ],
            "--scale 1e-320",
        ),
        (
            &[
                "track", "import", "ok.csv", "--scale", "0.001", "--fps", "1e-310", "--out",
                "t.csv",
            ],
            "a frame rate is from 0.01 to 10000",
        ),
        (
            &[
                "track",
                "import",
                "ok.csv",
                "--tank",
                "lens.toml",
                "--cm-per-pixel",
                "1e-320",
                "--fps",
                "30",
                "--out",
                "t.csv",
            ],
            "--cm-per-pixel 1e-320",
        ),
        (
            &[
                "track",
                "import",
                "ok.csv",
                "--scale",
                "0.001",
                "--fps",
                "30",
                "--min-likelihood",
                "nan",
                "--out",
                "t.csv",
            ],
            "--min-likelihood NaN",
        ),
    ];
    for (args, says) in cases {
        refused(&robofish_in(&dir, args), &format!("{args:?}"), says);
    }
    let frames = dir.join("frames");
    std::fs::create_dir_all(&frames).unwrap();
    png(&frames.join("frame_0001.png"), 1920, 1080);
    std::fs::write(dir.join("tank.toml"), TANK_1MM).unwrap();
    let o = robofish_in(
        &dir,
        &[
            "camera",
            "track",
            "frames",
            "--fps",
            "1e-310",
            "--tank",
            "tank.toml",
            "--out",
            "t.csv",
        ],
    );
    refused(
        &o,
        "camera track --fps 1e-310",
        "a frame rate is from 0.01 to 10000",
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn messages_speak_the_users_terms_and_name_what_was_given() {
    // Causes 8, 9 and 10: Rust's Debug forms, a flag that was not given, a focal length of 0.
    let dir = temp_dir("hostile-words");
    std::fs::write(
        dir.join("trex.csv"),
        "frame,time,X,Y,missing\n0,0,1,1,0\n17.5,0.5,1,1,0\n",
    )
    .unwrap();
    let o = robofish_in(&dir, &["track", "import", "trex.csv", "--out", "t.csv"]);
    refused(&o, "TRex frame 17.5", "17.5 is not a frame number");
    assert!(!stderr(&o).contains("Some("), "{}", stderr(&o));
    std::fs::write(
        dir.join("trex2.csv"),
        "frame,time,X,Y,missing\n0,0,1,1,0\n9223372036854775807,0.5,1,1,0\n",
    )
    .unwrap();
    let o = robofish_in(&dir, &["track", "import", "trex2.csv", "--out", "t.csv"]);
    assert_eq!(o.status.code(), Some(2), "{}", output_text(&o));
    assert!(!stderr(&o).contains("Some("), "{}", stderr(&o));
    python(
        &dir,
        r#"
import h5py, numpy as np
t = np.zeros((50, 1, 2))
with h5py.File('text_fps.h5', 'w') as f:
    f.create_dataset('trajectories', data=t)
    f.attrs['frames_per_second'] = '30'
with h5py.File('array_fps.h5', 'w') as f:
    f.create_dataset('trajectories', data=t)
    f.attrs['frames_per_second'] = np.array([30.0, 60.0])
"#,
    );
    let o = robofish_in(
        &dir,
        &[
            "track",
            "import",
            "text_fps.h5",
            "--scale",
            "0.001",
            "--out",
            "t.csv",
        ],
    );
    refused(
        &o,
        "a text frame rate",
        "frames_per_second: the text `30` is not a number",
    );
    let o = robofish_in(
        &dir,
        &[
            "track",
            "import",
            "array_fps.h5",
            "--scale",
            "0.001",
            "--out",
            "t.csv",
        ],
    );
    refused(
        &o,
        "an array frame rate",
        "frames_per_second: 2 values (30, 60) where one number is expected",
    );
    assert!(!stderr(&o).contains("F64Array"), "{}", stderr(&o));
    // identify plan names the tank file, not --run-m.
    let small = TANK_1MM
        .replace("length_m = 3.0", "length_m = 0.1")
        .replace("width_m = 2.0", "width_m = 0.1");
    std::fs::write(dir.join("floor-0.1m.toml"), small).unwrap();
    let o = robofish_in(
        &dir,
        &[
            "identify",
            "plan",
            "--tank",
            "floor-0.1m.toml",
            "--out",
            "plan.toml",
        ],
    );
    if o.status.code() == Some(2) && stderr(&o).contains("floor-0.1m.toml") {
        assert!(!stderr(&o).contains("--run-m"), "{}", stderr(&o));
    } else {
        panic!("identify plan on a 0.1 m floor: {}", output_text(&o));
    }
    // A focal length of 0 is refused at load, by its key.
    let zero = lens_tank().replace("fx_px = 1500\nfy_px = 1500", "fx_px = 0\nfy_px = 0");
    assert!(zero.contains("fx_px = 0"));
    std::fs::write(dir.join("zero.toml"), zero).unwrap();
    std::fs::write(dir.join("m.csv"), marker_csv(60)).unwrap();
    let o = robofish_in(
        &dir,
        &[
            "track",
            "import",
            "m.csv",
            "--tank",
            "zero.toml",
            "--fps",
            "30",
            "--out",
            "t.csv",
        ],
    );
    refused(&o, "fx_px = 0", "camera.fx_px");
    assert!(
        stderr(&o).contains("from 10 to 1000000 pixels"),
        "{}",
        stderr(&o)
    );
    // A marker CSV of many points, its lines longer than 64 KB, is still recognised.
    let wide: String = (0..90)
        .map(|f| {
            (0..4000)
                .map(|p| {
                    format!(
                        "{:.3},{:.3}",
                        1000.0 + p as f64 + f as f64,
                        500.0 + p as f64
                    )
                })
                .collect::<Vec<_>>()
                .join(",")
                + "\n"
        })
        .collect();
    assert!(wide.lines().next().unwrap().len() > 64 * 1024);
    std::fs::write(dir.join("wide.csv"), wide).unwrap();
    let o = robofish_in(
        &dir,
        &[
            "track",
            "import",
            "wide.csv",
            "--scale",
            "0.001",
            "--fps",
            "30",
            "--out",
            "wide-out.csv",
        ],
    );
    assert!(o.status.success(), "{}", output_text(&o));
    assert!(output_text(&o).contains("(markers)"), "{}", output_text(&o));
    // A one-frame track says so in words.
    std::fs::write(
        dir.join("one.csv"),
        "frame,time_s,head_x_m,head_y_m\n0,0,1,1\n",
    )
    .unwrap();
    let o = robofish_in(
        &dir,
        &["track", "import", "one.csv", "--out", "one-out.csv"],
    );
    assert!(
        !output_text(&o).contains("one frame frames"),
        "{}",
        output_text(&o)
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn count_flags_have_a_ceiling_said_in_their_help() {
    // Cause 13: identify --global-evaluations 18446744073709551615 ran until killed.
    let dir = temp_dir("hostile-counts");
    let o = robofish_in(
        &dir,
        &[
            "identify",
            "nothing.rrd",
            "--global-evaluations",
            "18446744073709551615",
        ],
    );
    refused(
        &o,
        "--global-evaluations u64::MAX",
        "--global-evaluations 18446744073709551615: from 0 to 20000",
    );
    let help = robofish_in(&dir, &["identify", "--help"]);
    assert!(
        output_text(&help).contains("at most 20000"),
        "{}",
        output_text(&help)
    );
    let o = robofish_in(&dir, &["optimize", "--budget", "18446744073709551615"]);
    assert_eq!(o.status.code(), Some(2), "{}", output_text(&o));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_dry_run_of_a_tank_too_small_for_its_tags_says_so() {
    let dir = temp_dir("hostile-small-tank");
    let small = TANK_1MM
        .replace("length_m = 3.0", "length_m = 0.4")
        .replace("width_m = 2.0", "width_m = 0.4");
    std::fs::write(dir.join("small.toml"), small).unwrap();
    let o = robofish_in(
        &dir,
        &[
            "sim",
            "--no-record",
            "--camera",
            "synthetic",
            "--tank",
            "small.toml",
        ],
    );
    refused(
        &o,
        "a 0.4 m dry-run tank",
        "too small for the synthetic camera",
    );
    assert!(!stderr(&o).contains("check the light"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(dir);
}
