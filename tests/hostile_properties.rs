//! Property tests of hostile input on the real binary: random values in a tracker's file
//! (0, subnormals, 1e308, inf, NaN among ordinary positions) through `track import` and
//! `kinematics`, and recordings with bits flipped or cut at random through every reader of a
//! recording. Whatever the bytes: no panic, no abort, and exit 0 only with result files free
//! of NaN and inf outside gaps.

use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::process::Output;
use std::sync::OnceLock;

mod common;
use common::{output_text, robofish_in};

/// A process that ended by itself (no signal: no abort, no crash), without a panic, with exit 0
/// or a refusal (2).
fn ended_cleanly(o: &Output, what: &str) {
    let text = output_text(o);
    assert!(
        matches!(o.status.code(), Some(0) | Some(2)),
        "{what}: exit {:?}: {text}",
        o.status
    );
    assert!(!text.contains("panicked"), "{what}: {text}");
}

/// Every cell of a result CSV is empty (a gap) or text or a finite number: never NaN or inf.
fn no_nan_or_inf(path: &Path, what: &str) {
    let text = std::fs::read_to_string(path).unwrap();
    for (i, line) in text.lines().enumerate() {
        for cell in line.split(',') {
            let lower = cell.trim().to_ascii_lowercase();
            assert!(
                !matches!(
                    lower.as_str(),
                    "nan" | "inf" | "-inf" | "+inf" | "infinity" | "-infinity"
                ),
                "{what}: {}:{}: `{cell}` in {line}",
                path.display(),
                i + 1
            );
            if let Ok(v) = lower.parse::<f64>() {
                assert!(
                    v.is_finite(),
                    "{what}: {}:{}: {cell}",
                    path.display(),
                    i + 1
                );
            }
        }
    }
}

/// A cell of a marker CSV: mostly an ordinary position of a swimming fish, sometimes a value
/// a broken tracker or script writes.
fn cell(ordinary: f64) -> impl Strategy<Value = String> {
    prop_oneof![
        85 => Just(format!("{ordinary:.3}")),
        2 => Just("0".to_string()),
        2 => Just("5e-324".to_string()),
        2 => Just("2.2e-308".to_string()),
        2 => Just("1e308".to_string()),
        1 => Just("-1e308".to_string()),
        2 => Just("inf".to_string()),
        2 => Just("nan".to_string()),
        2 => Just(String::new()),
    ]
}

/// A marker CSV of 90 frames of 4 points (a travelling wave, 1 px = 1 mm), each cell drawn.
fn marker_file() -> impl Strategy<Value = String> {
    let mut cells = vec![];
    for f in 0..90 {
        let t = f as f64 / 30.0;
        for p in 0..4 {
            let s = 0.24 * p as f64;
            let lateral =
                (0.02 + 0.1 * s * s) * (2.0 * std::f64::consts::PI * (s / 0.9 - 1.5 * t)).sin();
            cells.push(cell((0.8 + 0.2 * t - s) * 1000.0));
            cells.push(cell((0.6 - lateral) * 1000.0));
        }
    }
    cells.prop_map(|c| {
        c.chunks(8)
            .map(|row| row.join(","))
            .collect::<Vec<_>>()
            .join("\n")
            + "\n"
    })
}

fn dir() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| common::temp_dir("hostile-properties"))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, .. ProptestConfig::default() })]

    #[test]
    fn track_import_and_kinematics_never_panic_nor_write_nan(text in marker_file(), n in 0u32..1_000_000) {
        let dir = dir().join(format!("values-{n}"));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("m.csv"), &text).unwrap();
        let o = robofish_in(&dir, &["track", "import", "m.csv", "--scale", "0.001", "--fps", "30", "--out", "t.csv", "--force"]);
        ended_cleanly(&o, "track import");
        if o.status.success() {
            no_nan_or_inf(&dir.join("t.csv"), "track import");
        }
        let o = robofish_in(&dir, &["kinematics", "m.csv", "--scale", "0.001", "--fps", "30", "--out", "k.csv", "--beats", "b.csv", "--force"]);
        ended_cleanly(&o, "kinematics");
        if o.status.success() {
            no_nan_or_inf(&dir.join("k.csv"), "kinematics");
            no_nan_or_inf(&dir.join("b.csv"), "kinematics --beats");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// A short run's recording, made once.
fn run_recording() -> &'static Vec<u8> {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| {
        let rrd = dir().join("run.rrd");
        let o = robofish_in(
            dir(),
            &[
                "sim",
                "--headless",
                "--duration",
                "3",
                "--record",
                rrd.to_str().unwrap(),
            ],
        );
        assert!(o.status.success(), "{}", output_text(&o));
        std::fs::read(&rrd).unwrap()
    })
}

/// The recording with `bits` bits flipped from byte `at` on, then cut to `keep` of its length.
fn damaged(bytes: &[u8], at: usize, bits: &[u8], keep: f64) -> Vec<u8> {
    let mut out = bytes.to_vec();
    for (i, b) in bits.iter().enumerate() {
        let byte = (at + i * 7) % out.len();
        out[byte] ^= 1 << (b % 8);
    }
    let keep = ((out.len() as f64 * keep) as usize).max(1);
    out.truncate(keep);
    out
}

/// The recording cut after its `n`-th message, with 16 bits (two bytes) flipped at `offset`
/// into that message: the place in an Arrow message's schema where a flipped type id made
/// Arrow's decoder panic ("Type <UNKNOWN 243> not supported").
fn flipped_in_message(bytes: &[u8], starts: &[u64], n: usize, offset: usize) -> Vec<u8> {
    let start = starts[n] as usize;
    let end = starts.get(n + 1).map_or(bytes.len(), |e| *e as usize);
    let mut out = bytes[..end].to_vec();
    out[start + offset] ^= 0xff;
    out[start + offset + 1] ^= 0xff;
    out
}

#[test]
fn sixteen_bits_flipped_in_a_messages_schema_are_corruption_at_its_byte_and_never_a_panic() {
    // Cause 12: such a file panicked inside Arrow in inspect and profile from-rrd. Every
    // two-byte flip in the first 700 bytes of four Arrow messages, each read in-process (the
    // reader under every command), and the ones a decoder panicked on through the binary.
    let bytes = run_recording();
    let starts = robofish::recording::framing::message_offsets(
        &mut std::io::Cursor::new(bytes),
        bytes.len() as u64,
    )
    .unwrap();
    let dir = dir().join("schema-flips");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("flipped.rrd");
    let mut contained = vec![];
    for n in 4..8 {
        let size = (starts[n + 1] - starts[n]) as usize;
        for offset in 16..size.min(700) - 1 {
            std::fs::write(&file, flipped_in_message(bytes, &starts, n, offset)).unwrap();
            let read = std::panic::catch_unwind(|| {
                robofish::recording::reader::RecordingData::read(&file)
            });
            let Ok(read) = read else {
                panic!("the reader panicked on message {n} flipped at {offset}");
            };
            if let Ok(data) = read
                && let Some(robofish::recording::framing::Damage::Corrupt { offset: at, detail }) =
                    &data.damage
                && detail.contains("the decoder failed on it")
            {
                assert_eq!(*at, starts[n], "the damage is named at its message's byte");
                contained.push((n, offset));
            }
        }
    }
    assert!(
        !contained.is_empty(),
        "some flips made a decoder panic, and were contained"
    );
    for &(n, offset) in contained.iter().take(3) {
        std::fs::write(
            dir.join("run.rrd"),
            flipped_in_message(bytes, &starts, n, offset),
        )
        .unwrap();
        let o = robofish_in(&dir, &["inspect", "run.rrd"]);
        ended_cleanly(&o, "inspect");
        let text = output_text(&o);
        assert!(
            text.contains("CORRUPTED")
                && text.contains(&format!("corrupted at byte {}", starts[n])),
            "{text}"
        );
        for args in [
            &["profile", "from-rrd", "run.rrd", "-o", "p.toml", "--force"][..],
            &["kinematics", "run.rrd"],
            &["identify", "run.rrd", "--out", "fit"],
        ] {
            ended_cleanly(&robofish_in(&dir, args), &format!("{args:?}"));
        }
    }
    let _ = std::fs::remove_dir_all(dir);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, .. ProptestConfig::default() })]

    /// In-process: the reader under every command, on any damage.
    #[test]
    fn the_reader_never_panics_on_a_recordings_bytes(at in 0usize..1_000_000, bits in proptest::collection::vec(any::<u8>(), 0..64), keep in 0.01f64..1.0) {
        let bytes = damaged(run_recording(), at, &bits, keep);
        let file = dir().join(format!("read-{at}-{}.rrd", bits.len()));
        std::fs::write(&file, &bytes).unwrap();
        let read = std::panic::catch_unwind(|| robofish::recording::reader::RecordingData::read(&file));
        prop_assert!(read.is_ok(), "RecordingData::read panicked on {}", file.display());
        let inspected = std::panic::catch_unwind(|| robofish::recording::inspect::Inspection::of(&file));
        prop_assert!(inspected.is_ok(), "Inspection::of panicked on {}", file.display());
        let _ = std::fs::remove_file(file);
    }

    /// Through the binary: every command that reads a recording.
    #[test]
    fn every_reader_of_a_recording_ends_cleanly_on_damage(at in 0usize..1_000_000, bits in proptest::collection::vec(any::<u8>(), 1..32), keep in 0.05f64..1.0) {
        let bytes = damaged(run_recording(), at, &bits, keep);
        let dir = dir().join(format!("cmd-{at}-{}", bits.len()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("run.rrd"), &bytes).unwrap();
        std::fs::write(dir.join("m.csv"), "1,1,2,2,3,3\n2,2,3,3,4,4\n").unwrap();
        let runs: &[&[&str]] = &[
            &["inspect", "run.rrd"],
            &["inspect", "run.rrd", "--json"],
            &["profile", "from-rrd", "run.rrd", "-o", "p.toml"],
            &["kinematics", "run.rrd"],
            &["identify", "run.rrd", "--out", "fit"],
            &["track", "import", "m.csv", "--scale", "0.001", "--fps", "30", "--to", "run.rrd", "--offset", "0"],
        ];
        for args in runs {
            let o = robofish_in(&dir, args);
            ended_cleanly(&o, &format!("{args:?}"));
        }
        let _ = std::fs::remove_dir_all(dir);
    }
}
