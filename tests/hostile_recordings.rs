//! Recordings a user can damage (cut short by `kill -9` or a full disk, corrupted on the way)
//! and headless runs that must record every tick, identically from run to run.

use robofish::recording::framing::Damage;
use robofish::recording::reader::RecordingData;
use std::path::{Path, PathBuf};

mod common;
use common::{output_text as text, robofish, temp_dir};

/// `robofish play PROFILE --headless --record RRD`, read back.
fn play_recorded(profile: &str, rrd: &Path) -> RecordingData {
    let o = robofish(&[
        "play",
        profile,
        "--headless",
        "--record",
        rrd.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    RecordingData::read(rrd).unwrap()
}

fn headless_recording(dir: &Path) -> PathBuf {
    let rrd = dir.join("run.rrd");
    let o = robofish(&["sim", "--headless", "--record", rrd.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    rrd
}

/// The byte offsets of every message header after the stream header.
fn message_offsets(bytes: &[u8]) -> Vec<usize> {
    let mut out = vec![];
    let mut pos = 12;
    while pos + 16 <= bytes.len() {
        let kind = u64::from_le_bytes(bytes[pos..pos + 8].try_into().unwrap());
        let len = u64::from_le_bytes(bytes[pos + 8..pos + 16].try_into().unwrap()) as usize;
        out.push(pos);
        if kind == 0 {
            break;
        }
        pos += 16 + len;
    }
    out
}

#[test]
fn two_headless_recordings_of_the_tbf_sweep_are_complete_and_identical() {
    let dir = temp_dir("sweep");
    let profile = concat!(env!("CARGO_MANIFEST_DIR"), "/profiles/paper-tbf-sweep.toml");
    let mut series = vec![];
    for n in 0..2 {
        let rrd = dir.join(format!("sweep-{n}.rrd"));
        let data = play_recorded(profile, &rrd);
        assert!(data.damage.is_none(), "{:?}", data.damage);
        let ticks = data.scalars("/joints/angle_deg", "tick");
        let x = data.scalars("/state/x_m", "tick");
        let dropped = data.scalars("/recording/dropped_records", "tick");
        assert_eq!(dropped.last().map(|d| d.1), Some(0.0), "records dropped");
        // One row per tick, none missing: tick n at index n.
        assert!(ticks.len() > 10_000, "{} ticks", ticks.len());
        for (i, (t, _)) in ticks.iter().enumerate() {
            assert_eq!(*t, i as i64, "tick {i} missing");
        }
        eprintln!("recording {n}: {} ticks", ticks.len());
        series.push((ticks, x));
    }
    assert_eq!(series[0].0.len(), series[1].0.len());
    assert_eq!(series[0], series[1], "two runs recorded different series");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_recording_cut_anywhere_is_read_up_to_the_cut_and_said_to_be_cut_short() {
    let dir = temp_dir("cut");
    let rrd = headless_recording(&dir);
    let bytes = std::fs::read(&rrd).unwrap();
    let full = RecordingData::read(&rrd).unwrap();
    assert!(full.damage.is_none(), "{:?}", full.damage);
    let full_ticks = full.scalars("/state/x_m", "tick").len();
    let offsets = message_offsets(&bytes);
    assert!(offsets.len() > 5, "{} messages", offsets.len());
    let cut_path = dir.join("cut.rrd");
    // Inside a header, inside a payload, exactly between messages, and before the footer.
    let middle = offsets[offsets.len() / 2];
    for cut in [middle + 7, middle + 100, middle, bytes.len() - 10] {
        std::fs::write(&cut_path, &bytes[..cut]).unwrap();
        let data = RecordingData::read(&cut_path).unwrap();
        assert!(
            matches!(data.damage, Some(Damage::CutShort { .. })),
            "cut at {cut}: {:?}",
            data.damage
        );
        assert!(data.scalars("/state/x_m", "tick").len() <= full_ticks);
        let o = robofish(&["inspect", cut_path.to_str().unwrap()]);
        assert!(o.status.success(), "{}", text(&o));
        assert!(text(&o).contains("CUT SHORT"), "cut at {cut}: {}", text(&o));
        assert!(!text(&o).contains("CORRUPTED"), "{}", text(&o));
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn corrupted_bytes_are_reported_as_corrupted_and_absurd_lengths_allocate_nothing() {
    let dir = temp_dir("corrupt");
    let rrd = headless_recording(&dir);
    let bytes = std::fs::read(&rrd).unwrap();
    let offsets = message_offsets(&bytes);
    let at = offsets[offsets.len() / 2];
    let bad = dir.join("bad.rrd");
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("an exabyte length", {
            let mut b = bytes.clone();
            b[at + 8..at + 16].copy_from_slice(&(1u64 << 60).to_le_bytes());
            b
        }),
        ("an unknown message kind", {
            let mut b = bytes.clone();
            b[at..at + 8].copy_from_slice(&99u64.to_le_bytes());
            b
        }),
        ("a payload of zeros", {
            let mut b = bytes.clone();
            let len = u64::from_le_bytes(b[at + 8..at + 16].try_into().unwrap()) as usize;
            b[at + 16..at + 16 + len].fill(0);
            b
        }),
    ];
    for (what, b) in cases {
        std::fs::write(&bad, &b).unwrap();
        let data = RecordingData::read(&bad).unwrap();
        assert!(
            matches!(data.damage, Some(Damage::Corrupt { .. })),
            "{what}: {:?}",
            data.damage
        );
        for args in [
            vec!["inspect", bad.to_str().unwrap()],
            vec!["profile", "from-rrd", bad.to_str().unwrap(), "-o"],
        ] {
            let mut args = args;
            let out = dir.join("out.toml");
            if args[0] == "profile" {
                args.push(out.to_str().unwrap());
            }
            let o = robofish(&args);
            assert!(
                !text(&o).contains("panicked"),
                "{what} {args:?}: {}",
                text(&o)
            );
            assert!(
                o.status.code() == Some(0) || o.status.code() == Some(2),
                "{what} {args:?}: {:?} {}",
                o.status,
                text(&o)
            );
        }
        let o = robofish(&["inspect", bad.to_str().unwrap()]);
        assert!(text(&o).contains("CORRUPTED"), "{what}: {}", text(&o));
        assert!(!text(&o).contains("CUT SHORT"), "{what}: {}", text(&o));
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn files_that_are_no_recording_are_refused_by_name() {
    let dir = temp_dir("notrrd");
    let empty = dir.join("empty.rrd");
    std::fs::write(&empty, b"").unwrap();
    let zip = dir.join("zip.rrd");
    std::fs::write(&zip, b"PK\x03\x04 not a recording at all").unwrap();
    let cases = [
        (empty, "holds no recording"),
        (zip, "does not start with a Rerun stream header"),
        (dir.clone(), "not a regular file"),
        (PathBuf::from("/dev/urandom"), "not a regular file"),
        (dir.join("missing.rrd"), "cannot open the recording"),
    ];
    for (path, message) in cases {
        let o = robofish(&["inspect", path.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{}: {}", path.display(), text(&o));
        assert!(
            text(&o).contains(message),
            "{}: {}",
            path.display(),
            text(&o)
        );
        assert!(text(&o).contains(path.to_str().unwrap()), "{}", text(&o));
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_headless_play_recording_carries_the_live_metrics_once_a_second() {
    let dir = temp_dir("live-metrics");
    let rrd = dir.join("turn.rrd");
    let profile = concat!(env!("CARGO_MANIFEST_DIR"), "/profiles/turn.toml");
    let data = play_recorded(profile, &rrd);
    let speed = data.scalars("/metrics/speed_m_s", "time");
    let seconds = data
        .scalars("/params/frequency_hz", "time")
        .last()
        .map_or(0.0, |(t, _)| *t as f64 * 1e-9);
    // One per second once the first beat is complete, and the final report's.
    assert!(
        speed.len() as f64 >= seconds - 3.0,
        "{} live metrics over {seconds:.0} s",
        speed.len()
    );
    assert!(speed.iter().all(|(_, v)| v.is_finite() && *v >= 0.0));
    let _ = std::fs::remove_dir_all(dir);
}
