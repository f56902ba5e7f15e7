//! The worked examples of `docs/protocol.md` are true: each `packet` line is the header and body
//! of its `frame` line (COBS of the packet and its CRC-16/CCITT-FALSE, then `00`), the frame
//! decodes on the host, and the host's encoder writes exactly that frame.

use robofish::protocol::FrameDecoder;
use robofish::protocol::encode_frame;
use robofish::protocol::frame::CRC16;

fn hex_bytes(words: &[&str]) -> Vec<u8> {
    words
        .iter()
        .map(|w| u8::from_str_radix(w, 16).unwrap_or_else(|_| panic!("not hex: {w}")))
        .collect()
}

/// Every (packet, frame) pair of the worked examples, in order.
fn examples() -> Vec<(Vec<u8>, Vec<u8>)> {
    let doc =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/protocol.md")).unwrap();
    let section = doc
        .split("## Worked examples")
        .nth(1)
        .unwrap()
        .split("\n## ")
        .next()
        .unwrap();
    let mut pairs = vec![];
    let mut packet: Option<Vec<u8>> = None;
    for line in section.lines() {
        let words: Vec<&str> = line.split_whitespace().collect();
        // Either "packet .. " then "frame .." lines, or both on one line.
        let mut rest = &words[..];
        while let Some((&head, tail)) = rest.split_first() {
            let end = tail
                .iter()
                .position(|w| *w == "packet" || *w == "frame")
                .unwrap_or(tail.len());
            match head {
                "packet" => packet = Some(hex_bytes(&tail[..end])),
                "frame" => pairs.push((
                    packet.take().expect("a frame line follows its packet"),
                    hex_bytes(&tail[..end]),
                )),
                _ => break,
            }
            rest = &tail[end..];
        }
    }
    pairs
}

#[test]
fn every_worked_example_is_what_the_encoder_writes() {
    let pairs = examples();
    assert_eq!(
        pairs.len(),
        7,
        "HELLO, SETPOINT, HEARTBEAT, ARM, DISARM, E-STOP, TELEMETRY"
    );
    for (packet, frame) in pairs {
        assert_eq!(
            frame.last(),
            Some(&0),
            "{frame:02X?} ends with its delimiter"
        );
        let decoded = cobs::decode_vec(&frame[..frame.len() - 1]).unwrap();
        let (body, crc) = decoded.split_at(decoded.len() - 2);
        assert_eq!(
            body,
            &packet[..],
            "the packet line is the frame without its CRC"
        );
        assert_eq!(
            u16::from_le_bytes([crc[0], crc[1]]),
            CRC16.checksum(&packet),
            "{packet:02X?}"
        );
        let mut decoder = FrameDecoder::default();
        let results = decoder.push(&frame);
        let (seq, message) = results[0].clone().unwrap();
        assert_eq!(encode_frame(seq, &message), frame, "{message:?}");
    }
}
