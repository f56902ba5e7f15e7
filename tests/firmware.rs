//! The firmware's protocol header, compiled with g++ and fed frames from the Rust encoder
//! (shared test vectors); the frames it encodes come back through the Rust decoder.

use robofish::protocol::{FrameDecoder, Message, encode_frame};
use std::fmt::Write;
use std::path::Path;
use std::process::Command;

fn hex(bytes: &[u8]) -> String {
    bytes.iter().fold(String::new(), |mut s, b| {
        let _ = write!(s, "{b:02x}");
        s
    })
}

fn unhex(s: &str) -> Vec<u8> {
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
        .collect()
}

#[test]
fn firmware_header_passes_its_host_test_on_rust_made_frames() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("firmware");
    let dir = std::env::temp_dir().join(format!("robofish-fw-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let binary = dir.join("host_test");
    let compiled = Command::new("g++")
        .args(["-std=c++17", "-Wall", "-Wextra", "-Werror", "-O1", "-o"])
        .arg(&binary)
        .arg(root.join("test/host_test.cpp"))
        .output()
        .expect("g++ is needed to test the firmware header");
    assert!(
        compiled.status.success(),
        "{}",
        String::from_utf8_lossy(&compiled.stderr)
    );

    let frames: Vec<(&str, Vec<u8>)> = vec![
        ("ARM", encode_frame(1, &Message::Arm)),
        ("DISARM", encode_frame(2, &Message::Disarm)),
        ("ESTOP", encode_frame(3, &Message::EStop)),
        (
            "HEARTBEAT",
            encode_frame(
                4,
                &Message::Heartbeat {
                    host_time_ms: 0x0102_0304,
                },
            ),
        ),
        (
            "SETPOINT_1600_1400",
            encode_frame(5, &Message::Setpoint(vec![1600, 1400])),
        ),
        (
            "SETPOINT_2500_500",
            encode_frame(6, &Message::Setpoint(vec![2500, 500])),
        ),
        (
            "GARBAGE",
            vec![0x13, 0x37, 0xFF, 0x02, 0x00, 0x55, 0x01, 0x01, 0x00],
        ),
    ];
    let vectors = dir.join("vectors.txt");
    let text: String = frames
        .iter()
        .map(|(n, b)| format!("{n} {}\n", hex(b)))
        .collect();
    std::fs::write(&vectors, text).unwrap();
    let run = Command::new(&binary).arg(&vectors).output().unwrap();
    let out = String::from_utf8_lossy(&run.stdout);
    assert!(run.status.success(), "{out}");
    let last = out.lines().last().unwrap();
    assert!(last.ends_with("passed, 0 failed"), "{out}");

    // The board's own frames decode on the host.
    let frame_of = |name: &str| {
        let line = out.lines().find(|l| l.starts_with(name)).unwrap();
        let mut d = FrameDecoder::default();
        d.push(&unhex(line.split_whitespace().nth(1).unwrap()))
            .remove(0)
            .unwrap()
    };
    match frame_of("HELLO").1 {
        Message::Hello(h) => {
            assert_eq!((h.protocol, h.joints.len()), (1, 2));
            assert_eq!((h.joints[1].min_us, h.joints[1].max_us), (950, 2050));
        }
        m => panic!("{m:?}"),
    }
    match frame_of("TELEMETRY") {
        (1, Message::Telemetry(t)) => {
            assert_eq!(t.pulses_us, vec![1600, 1400]);
            assert_eq!(t.echo_ms, 0x0102_0304);
            assert_eq!(t.last_seq, 4);
            assert!(t.armed && !t.estop_latched);
            assert_eq!(t.loop_time_us, 412);
            assert!(t.rx_errors >= 2);
        }
        m => panic!("{m:?}"),
    }
    let _ = std::fs::remove_dir_all(dir);
}
