//! The messages and their bodies (little-endian).

/// Per-joint pulse limits the board enforces whatever the host sends.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct JointLimits {
    /// The shortest pulse the board drives.
    pub min_us: u16,
    /// The longest.
    pub max_us: u16,
    /// Where it holds a joint at rest.
    pub neutral_us: u16,
}

/// The board introduces itself after reset.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Hello {
    /// The firmware's major version.
    pub firmware_major: u8,
    /// The firmware's minor version.
    pub firmware_minor: u8,
    /// The protocol version it speaks.
    pub protocol: u8,
    /// Each joint's pulse limits.
    pub joints: Vec<JointLimits>,
}

/// The board's report, sent after every valid frame it receives and at least every 100 ms.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Telemetry {
    /// Sequence number of the last valid frame received.
    pub last_seq: u16,
    /// The `host_time_ms` of the last heartbeat, echoed for the round-trip time.
    pub echo_ms: u32,
    /// Pulses being driven now.
    pub pulses_us: Vec<u16>,
    /// Frames rejected (bad COBS, CRC, version, length) since boot.
    pub rx_errors: u16,
    /// The board is armed (it follows set-points).
    pub armed: bool,
    /// An E-STOP is latched (until the next ARM).
    pub estop_latched: bool,
    /// The receive watchdog has fired since the last ARM.
    pub watchdog_tripped: bool,
    /// The board came up from a reset by the AVR watchdog (its loop hung); until the next ARM.
    pub watchdog_reset: bool,
    /// Duration of the firmware's main loop.
    pub loop_time_us: u16,
}

#[derive(Clone, Debug, PartialEq, Eq)]
/// Every message of the protocol (docs/protocol.md).
pub enum Message {
    /// Board to host, at boot and until the first valid frame: who it is and its limits.
    Hello(Hello),
    /// Host to board: one pulse per joint, in microseconds.
    Setpoint(Vec<u16>),
    /// Host to board: keeps the link alive; the time comes back in telemetry.
    Heartbeat {
        /// The host's clock, echoed in TELEMETRY for the round trip.
        host_time_ms: u32,
    },
    /// Host to board: follow set-points from now on.
    Arm,
    /// Host to board: neutral, ignore set-points.
    Disarm,
    /// Host to board: neutral at once, latched until ARM.
    EStop,
    /// Board to host: its state, after every valid frame and at least every 100 ms.
    Telemetry(Telemetry),
}

const HELLO: u8 = 0x01;
const SETPOINT: u8 = 0x10;
const HEARTBEAT: u8 = 0x11;
const ARM: u8 = 0x12;
const DISARM: u8 = 0x13;
const ESTOP: u8 = 0x14;
const TELEMETRY: u8 = 0x20;

/// Why a body does not parse.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum BodyError {
    #[error("unknown message type 0x{0:02x}")]
    /// A message type the protocol does not have.
    UnknownType(u8),
    #[error("message type 0x{kind:02x} with a body of {len} bytes")]
    /// A body of the wrong length for its type.
    Length {
        /// The message type.
        kind: u8,
        /// The body's length in bytes.
        len: usize,
    },
}

fn u16_at(b: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([b[i], b[i + 1]])
}

fn u32_at(b: &[u8], i: usize) -> u32 {
    u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]])
}

/// A SETPOINT's body: the count, then each pulse (little-endian microseconds).
pub fn write_setpoint_body(pulses_us: &[u16], b: &mut impl Extend<u8>) {
    b.extend([pulses_us.len() as u8]);
    for v in pulses_us {
        b.extend(v.to_le_bytes());
    }
}

/// The kind byte of a SETPOINT.
pub const SETPOINT_KIND: u8 = SETPOINT;

impl Message {
    /// The type byte of this message.
    pub fn kind(&self) -> u8 {
        match self {
            Message::Hello(_) => HELLO,
            Message::Setpoint(_) => SETPOINT,
            Message::Heartbeat { .. } => HEARTBEAT,
            Message::Arm => ARM,
            Message::Disarm => DISARM,
            Message::EStop => ESTOP,
            Message::Telemetry(_) => TELEMETRY,
        }
    }

    /// The body's bytes.
    pub fn body(&self) -> Vec<u8> {
        let mut b = vec![];
        self.write_body(&mut b);
        b
    }

    /// Writes the body into `b`: a `Vec`, or a frame's fixed buffer on the control loop's path.
    pub fn write_body(&self, b: &mut impl Extend<u8>) {
        match self {
            Message::Hello(h) => {
                b.extend([
                    h.firmware_major,
                    h.firmware_minor,
                    h.protocol,
                    h.joints.len() as u8,
                ]);
                for j in &h.joints {
                    for v in [j.min_us, j.max_us, j.neutral_us] {
                        b.extend(v.to_le_bytes());
                    }
                }
            }
            Message::Setpoint(p) => write_setpoint_body(p, b),
            Message::Heartbeat { host_time_ms } => b.extend(host_time_ms.to_le_bytes()),
            Message::Arm | Message::Disarm | Message::EStop => {}
            Message::Telemetry(t) => {
                b.extend(t.last_seq.to_le_bytes());
                b.extend(t.echo_ms.to_le_bytes());
                b.extend([t.pulses_us.len() as u8]);
                for v in &t.pulses_us {
                    b.extend(v.to_le_bytes());
                }
                b.extend(t.rx_errors.to_le_bytes());
                b.extend([u8::from(t.armed)
                    | u8::from(t.estop_latched) << 1
                    | u8::from(t.watchdog_tripped) << 2
                    | u8::from(t.watchdog_reset) << 3]);
                b.extend(t.loop_time_us.to_le_bytes());
            }
        }
    }

    /// The message of type `kind` with body `b`.
    pub fn parse(kind: u8, b: &[u8]) -> Result<Self, BodyError> {
        let len_error = || BodyError::Length { kind, len: b.len() };
        let need = |n: usize| {
            if b.len() == n {
                Ok(())
            } else {
                Err(len_error())
            }
        };
        Ok(match kind {
            HELLO => {
                let n = *b.get(3).ok_or_else(len_error)? as usize;
                need(4 + 6 * n)?;
                Message::Hello(Hello {
                    firmware_major: b[0],
                    firmware_minor: b[1],
                    protocol: b[2],
                    joints: (0..n)
                        .map(|j| {
                            let i = 4 + 6 * j;
                            JointLimits {
                                min_us: u16_at(b, i),
                                max_us: u16_at(b, i + 2),
                                neutral_us: u16_at(b, i + 4),
                            }
                        })
                        .collect(),
                })
            }
            SETPOINT => {
                let n = *b.first().ok_or_else(len_error)? as usize;
                need(1 + 2 * n)?;
                Message::Setpoint((0..n).map(|j| u16_at(b, 1 + 2 * j)).collect())
            }
            HEARTBEAT => {
                need(4)?;
                Message::Heartbeat {
                    host_time_ms: u32_at(b, 0),
                }
            }
            ARM | DISARM | ESTOP => {
                need(0)?;
                match kind {
                    ARM => Message::Arm,
                    DISARM => Message::Disarm,
                    _ => Message::EStop,
                }
            }
            TELEMETRY => {
                let n = *b.get(6).ok_or_else(len_error)? as usize;
                need(7 + 2 * n + 5)?;
                let tail = 7 + 2 * n;
                let flags = b[tail + 2];
                Message::Telemetry(Telemetry {
                    last_seq: u16_at(b, 0),
                    echo_ms: u32_at(b, 2),
                    pulses_us: (0..n).map(|j| u16_at(b, 7 + 2 * j)).collect(),
                    rx_errors: u16_at(b, tail),
                    armed: flags & 1 != 0,
                    estop_latched: flags & 2 != 0,
                    watchdog_tripped: flags & 4 != 0,
                    watchdog_reset: flags & 8 != 0,
                    loop_time_us: u16_at(b, tail + 3),
                })
            }
            other => return Err(BodyError::UnknownType(other)),
        })
    }
}
