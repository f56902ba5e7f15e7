#![warn(missing_docs)]
//! The serial protocol between the host and the Arduino (documented in `docs/protocol.md`):
//! COBS-framed packets, each `[version][type][seq lo][seq hi][body...][crc lo][crc hi]`, with a
//! CRC-16/CCITT-FALSE over everything before it, terminated by a zero byte. A receiver
//! resynchronises at the next zero after any garbage.

pub mod frame;
pub mod message;

pub use frame::{
    FrameBytes, FrameDecoder, FrameError, encode_frame, encode_frame_bytes, encode_message_bytes,
};
pub use message::{Hello, JointLimits, Message, Telemetry};

/// Protocol version carried in every frame; both ends refuse another.
pub const PROTOCOL_VERSION: u8 = 1;
/// The largest packet before COBS (header, body and CRC).
pub const MAX_PACKET: usize = 48;
/// The firmware's receive watchdog: no valid frame for this long and it goes neutral, disarmed.
pub const WATCHDOG_MS: u32 = 300;
/// Default line rate.
pub const BAUD: u32 = 115_200;
/// The pulse widths any hobby servo takes, in microseconds: the widest a calibration may hold,
/// and the range a calibration jog moves in.
pub const SERVO_PULSE_MIN_US: f64 = 500.0;
/// The longest servo pulse anything may ask for.
pub const SERVO_PULSE_MAX_US: f64 = 2500.0;
