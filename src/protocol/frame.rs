//! Framing: packet = header + body + CRC, COBS-encoded, zero-terminated; and a stream decoder
//! that survives anything the line throws at it.

use super::message::{BodyError, Message};
use super::{MAX_PACKET, PROTOCOL_VERSION};
use crc::{CRC_16_IBM_3740, Crc};

/// CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF), as the firmware computes it.
pub const CRC16: Crc<u16> = Crc::<u16>::new(&CRC_16_IBM_3740);

/// The bytes to put on the line for `message` with sequence number `seq`, delimiter included.
pub fn encode_frame(seq: u16, message: &Message) -> Vec<u8> {
    let mut packet = vec![PROTOCOL_VERSION, message.kind()];
    packet.extend(seq.to_le_bytes());
    message.write_body(&mut packet);
    let crc = CRC16.checksum(&packet);
    packet.extend(crc.to_le_bytes());
    let mut out = cobs::encode_vec(&packet);
    out.push(0);
    out
}

/// The longest frame on the line: the longest packet, COBS-encoded, and its delimiter.
pub const MAX_FRAME: usize = cobs::max_encoding_length(MAX_PACKET) + 1;

/// One frame in a fixed buffer: what the control loop sends every tick without allocating.
#[derive(Clone, Debug)]
pub struct FrameBytes {
    bytes: [u8; MAX_FRAME],
    len: usize,
}

impl std::ops::Deref for FrameBytes {
    type Target = [u8];
    fn deref(&self) -> &[u8] {
        &self.bytes[..self.len]
    }
}

/// A packet being written into a fixed buffer; what does not fit is noted, not written.
pub struct PacketBuffer {
    bytes: [u8; MAX_PACKET],
    len: usize,
    overflow: bool,
}

impl Extend<u8> for PacketBuffer {
    fn extend<I: IntoIterator<Item = u8>>(&mut self, iter: I) {
        for b in iter {
            match self.bytes.get_mut(self.len) {
                Some(slot) => {
                    *slot = b;
                    self.len += 1;
                }
                None => self.overflow = true,
            }
        }
    }
}

/// [`encode_frame`] into a fixed buffer; `None` when the packet is too long for the line.
pub fn encode_message_bytes(seq: u16, message: &Message) -> Option<FrameBytes> {
    encode_frame_bytes(seq, message.kind(), |b| message.write_body(b))
}

/// The frame for a packet of `kind` whose body `write_body` writes, in a fixed buffer; `None`
/// when the packet is longer than [`MAX_PACKET`] (the board would refuse it).
pub fn encode_frame_bytes(
    seq: u16,
    kind: u8,
    write_body: impl FnOnce(&mut PacketBuffer),
) -> Option<FrameBytes> {
    let mut packet = PacketBuffer {
        bytes: [0; MAX_PACKET],
        len: 0,
        overflow: false,
    };
    packet.extend([PROTOCOL_VERSION, kind]);
    packet.extend(seq.to_le_bytes());
    write_body(&mut packet);
    let crc = CRC16.checksum(&packet.bytes[..packet.len]);
    packet.extend(crc.to_le_bytes());
    if packet.overflow {
        return None;
    }
    let mut out = FrameBytes {
        bytes: [0; MAX_FRAME],
        len: 0,
    };
    // The buffer holds the longest packet's encoding and the delimiter (zeroed above).
    out.len = cobs::encode(&packet.bytes[..packet.len], &mut out.bytes) + 1;
    Some(out)
}

/// Why a frame was rejected.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    #[error("frame longer than {MAX_PACKET} bytes")]
    /// Longer than any frame of the protocol.
    TooLong,
    #[error("bad COBS encoding")]
    /// The COBS encoding is broken.
    Cobs,
    #[error("frame of {0} bytes is shorter than a header and CRC")]
    /// Fewer bytes than a header and a CRC.
    TooShort(usize),
    #[error("CRC mismatch")]
    /// The CRC does not match.
    Crc,
    #[error("protocol version {0}, expected {PROTOCOL_VERSION}")]
    /// Another protocol version.
    Version(u8),
    #[error(transparent)]
    /// The frame is whole but its body is not a message.
    Body(#[from] BodyError),
}

/// Decodes a byte stream into messages, counting what it rejects.
#[derive(Clone, Debug, Default)]
pub struct FrameDecoder {
    buffer: Vec<u8>,
    /// Dropping bytes until the next delimiter (after an over-long frame).
    skipping: bool,
    /// Frames rejected so far.
    pub errors: u64,
    /// Frames decoded so far.
    pub frames: u64,
}

impl FrameDecoder {
    /// Feeds bytes; returns every complete frame's result in order.
    pub fn push(&mut self, bytes: &[u8]) -> Vec<Result<(u16, Message), FrameError>> {
        let mut out = vec![];
        for &b in bytes {
            if b != 0 {
                if self.skipping {
                    continue;
                }
                if self.buffer.len() >= cobs::max_encoding_length(MAX_PACKET) {
                    self.skipping = true;
                    self.buffer.clear();
                    self.errors += 1;
                    out.push(Err(FrameError::TooLong));
                    continue;
                }
                self.buffer.push(b);
                continue;
            }
            if std::mem::take(&mut self.skipping) || self.buffer.is_empty() {
                self.buffer.clear();
                continue;
            }
            let result = decode_packet(&self.buffer);
            self.buffer.clear();
            match &result {
                Ok(_) => self.frames += 1,
                Err(_) => self.errors += 1,
            }
            out.push(result);
        }
        out
    }
}

fn decode_packet(encoded: &[u8]) -> Result<(u16, Message), FrameError> {
    let packet = cobs::decode_vec(encoded).map_err(|_| FrameError::Cobs)?;
    if packet.len() < 6 {
        return Err(FrameError::TooShort(packet.len()));
    }
    if packet.len() > MAX_PACKET {
        return Err(FrameError::TooLong);
    }
    let (data, crc) = packet.split_at(packet.len() - 2);
    if CRC16.checksum(data) != u16::from_le_bytes([crc[0], crc[1]]) {
        return Err(FrameError::Crc);
    }
    if data[0] != PROTOCOL_VERSION {
        return Err(FrameError::Version(data[0]));
    }
    let seq = u16::from_le_bytes([data[2], data[3]]);
    Ok((seq, Message::parse(data[1], &data[4..])?))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::message::{Hello, JointLimits, SETPOINT_KIND, Telemetry};
    use proptest::prelude::*;

    pub fn every_message() -> Vec<Message> {
        vec![
            Message::Hello(Hello {
                firmware_major: 1,
                firmware_minor: 0,
                protocol: PROTOCOL_VERSION,
                joints: vec![
                    JointLimits {
                        min_us: 900,
                        max_us: 2100,
                        neutral_us: 1500,
                    },
                    JointLimits {
                        min_us: 950,
                        max_us: 2050,
                        neutral_us: 1500,
                    },
                ],
            }),
            Message::Setpoint(vec![1500, 1712]),
            Message::Heartbeat {
                host_time_ms: 123_456,
            },
            Message::Arm,
            Message::Disarm,
            Message::EStop,
            Message::Telemetry(Telemetry {
                last_seq: 513,
                echo_ms: 123_456,
                pulses_us: vec![1500, 1712],
                rx_errors: 3,
                armed: true,
                estop_latched: false,
                watchdog_tripped: true,
                watchdog_reset: false,
                loop_time_us: 412,
            }),
        ]
    }

    #[test]
    fn every_message_round_trips() {
        for (i, m) in every_message().into_iter().enumerate() {
            let bytes = encode_frame(i as u16 * 257, &m);
            assert_eq!(
                bytes.iter().filter(|b| **b == 0).count(),
                1,
                "one delimiter"
            );
            let mut d = FrameDecoder::default();
            assert_eq!(d.push(&bytes), vec![Ok((i as u16 * 257, m))]);
        }
    }

    #[test]
    fn the_fixed_buffer_encoder_writes_the_same_bytes() {
        for (i, m) in every_message().into_iter().enumerate() {
            let seq = i as u16 * 4099;
            let fixed = encode_message_bytes(seq, &m).expect("fits");
            assert_eq!(&*fixed, encode_frame(seq, &m).as_slice(), "{m:?}");
        }
        let setpoint = encode_frame_bytes(7, SETPOINT_KIND, |b| {
            crate::protocol::message::write_setpoint_body(&[1500, 1712], b)
        })
        .unwrap();
        assert_eq!(
            &*setpoint,
            encode_frame(7, &Message::Setpoint(vec![1500, 1712])).as_slice()
        );
        // A packet longer than the line allows is refused, not cut.
        let long = Message::Setpoint(vec![1500; 30]);
        assert!(encode_message_bytes(1, &long).is_none());
        let mut longest = vec![1500; (MAX_PACKET - 7) / 2];
        assert!(encode_message_bytes(1, &Message::Setpoint(longest.clone())).is_some());
        longest.push(1500);
        assert!(encode_message_bytes(1, &Message::Setpoint(longest)).is_none());
    }

    #[test]
    fn crc_is_ccitt_false() {
        assert_eq!(CRC16.checksum(b"123456789"), 0x29B1);
    }

    proptest! {
        #[test]
        fn random_bytes_never_panic_and_a_valid_frame_after_them_decodes(garbage in proptest::collection::vec(any::<u8>(), 0..300)) {
            let mut d = FrameDecoder::default();
            let _ = d.push(&garbage);
            // A delimiter ends whatever the garbage left half-done; then a good frame decodes.
            let mut bytes = vec![0];
            bytes.extend(encode_frame(7, &Message::Arm));
            let out = d.push(&bytes);
            prop_assert_eq!(out.last(), Some(&Ok((7, Message::Arm))));
        }

        #[test]
        fn corrupted_frames_are_rejected_and_counted(flip in 0usize..12, bit in 0u8..8, cut in 1usize..10) {
            let good = encode_frame(9, &Message::Setpoint(vec![1400, 1600]));
            let mut corrupt = good.clone();
            let i = flip % (corrupt.len() - 1);
            corrupt[i] ^= 1 << bit;
            let mut d = FrameDecoder::default();
            let out = d.push(&corrupt);
            // A flipped bit never yields a different valid message.
            for m in out.iter().flatten() {
                prop_assert_eq!(m, &(9, Message::Setpoint(vec![1400, 1600])));
            }
            let mut truncated = good[..good.len().saturating_sub(cut + 1)].to_vec();
            truncated.push(0);
            let before = d.errors;
            let out = d.push(&truncated);
            prop_assert!(out.iter().all(|r| r.is_err()));
            prop_assert!(d.errors > before || out.is_empty());
        }
    }
}
