//! The firmware's state machine in Rust, for the emulator: the same rules as
//! `firmware/robofish/robofish_protocol.h` (boot disarmed at neutral, 300 ms receive watchdog,
//! e-stop latched until ARM, every pulse clamped to the board's limits), plus a model of the
//! servos following their pulses at the HS-5646WP's top speed.

use crate::protocol::{
    FrameDecoder, Hello, JointLimits, Message, PROTOCOL_VERSION, Telemetry, WATCHDOG_MS,
    encode_frame,
};

/// Telemetry at least this often, as the firmware promises it.
pub const TELEMETRY_MS: u32 = 100;
/// When the periodic telemetry goes out: early enough that a loop of up to 5 ms (the emulator's
/// is 2 ms, plus the scheduler's delay) still keeps [`TELEMETRY_MS`].
const TELEMETRY_DUE_MS: u32 = TELEMETRY_MS - 5;
/// HELLO repeats this often until a first valid frame arrives.
pub const HELLO_MS: u32 = 500;

#[derive(Clone, Debug, PartialEq)]
pub struct BoardStatus {
    pub armed: bool,
    pub estop_latched: bool,
    pub watchdog_tripped: bool,
    pub commanded_us: Vec<u16>,
    /// Where the modelled servo horns are, in pulse units.
    pub servo_us: Vec<f64>,
    pub rx_errors: u16,
    pub frames: u64,
    /// Every set-point pulse received, before clamping (for checking what the host sends).
    pub max_received_us: u16,
    pub min_received_us: u16,
    /// The board's clock when it last looked at its line and watchdog (milliseconds).
    pub now_ms: u64,
}

pub struct EmulatedBoard {
    limits: Vec<JointLimits>,
    decoder: FrameDecoder,
    pub status: BoardStatus,
    /// Servo speed in microseconds of pulse per second.
    servo_rate_us_per_s: f64,
    heard: bool,
    last_valid_ms: u32,
    last_seq: u16,
    echo_ms: u32,
    tx_seq: u16,
    last_telemetry_ms: u32,
    last_hello_ms: Option<u32>,
}

impl EmulatedBoard {
    pub fn new(limits: Vec<JointLimits>, servo_rate_us_per_s: f64) -> Self {
        let neutral: Vec<u16> = limits.iter().map(|l| l.neutral_us).collect();
        Self {
            status: BoardStatus {
                armed: false,
                estop_latched: false,
                watchdog_tripped: false,
                servo_us: neutral.iter().map(|&p| f64::from(p)).collect(),
                commanded_us: neutral,
                rx_errors: 0,
                frames: 0,
                max_received_us: 0,
                min_received_us: u16::MAX,
                now_ms: 0,
            },
            limits,
            decoder: FrameDecoder::default(),
            servo_rate_us_per_s,
            heard: false,
            last_valid_ms: 0,
            last_seq: 0,
            echo_ms: 0,
            tx_seq: 0,
            last_telemetry_ms: 0,
            last_hello_ms: None,
        }
    }

    fn go_neutral(&mut self) {
        self.status.armed = false;
        self.status.commanded_us = self.limits.iter().map(|l| l.neutral_us).collect();
    }

    fn next_seq(&mut self) -> u16 {
        self.tx_seq = self.tx_seq.wrapping_add(1);
        self.tx_seq
    }

    pub fn hello(&mut self) -> Vec<u8> {
        let seq = self.next_seq();
        encode_frame(
            seq,
            &Message::Hello(Hello {
                firmware_major: 1,
                firmware_minor: 0,
                protocol: PROTOCOL_VERSION,
                joints: self.limits.clone(),
            }),
        )
    }

    fn telemetry(&mut self, now_ms: u32) -> Vec<u8> {
        self.last_telemetry_ms = now_ms;
        let s = &self.status;
        let t = Telemetry {
            last_seq: self.last_seq,
            echo_ms: self.echo_ms,
            pulses_us: s.commanded_us.clone(),
            rx_errors: s.rx_errors,
            armed: s.armed,
            estop_latched: s.estop_latched,
            watchdog_tripped: s.watchdog_tripped,
            watchdog_reset: false,
            loop_time_us: 180,
        };
        let seq = self.next_seq();
        encode_frame(seq, &Message::Telemetry(t))
    }

    /// Bytes from the host; returns the bytes to send back.
    pub fn on_bytes(&mut self, bytes: &[u8], now_ms: u32) -> Vec<u8> {
        let mut out = vec![];
        for result in self.decoder.push(bytes) {
            let Ok((seq, message)) = result else {
                self.status.rx_errors = self.status.rx_errors.saturating_add(1);
                continue;
            };
            let accepted = match message {
                Message::Setpoint(p) if p.len() == self.limits.len() => {
                    for &v in &p {
                        self.status.max_received_us = self.status.max_received_us.max(v);
                        self.status.min_received_us = self.status.min_received_us.min(v);
                    }
                    if self.status.armed {
                        for (j, v) in p.into_iter().enumerate() {
                            let l = self.limits[j];
                            self.status.commanded_us[j] = v.clamp(l.min_us, l.max_us);
                        }
                    }
                    true
                }
                Message::Heartbeat { host_time_ms } => {
                    self.echo_ms = host_time_ms;
                    true
                }
                Message::Arm => {
                    self.status.armed = true;
                    self.status.estop_latched = false;
                    self.status.watchdog_tripped = false;
                    true
                }
                Message::Disarm => {
                    self.go_neutral();
                    true
                }
                Message::EStop => {
                    self.go_neutral();
                    self.status.estop_latched = true;
                    true
                }
                // Board-to-host messages, or a set-point of the wrong size.
                _ => false,
            };
            if !accepted {
                self.status.rx_errors = self.status.rx_errors.saturating_add(1);
                continue;
            }
            self.status.frames += 1;
            self.last_seq = seq;
            self.last_valid_ms = now_ms;
            self.heard = true;
            out.extend(self.telemetry(now_ms));
        }
        out
    }

    /// The board's loop at `now_ms`, `dt_s` after the last: watchdog, servos, periodic frames.
    pub fn tick(&mut self, now_ms: u32, dt_s: f64) -> Vec<u8> {
        let mut out = vec![];
        if self.heard && now_ms.wrapping_sub(self.last_valid_ms) > WATCHDOG_MS {
            if self.status.armed {
                self.status.watchdog_tripped = true;
            }
            self.go_neutral();
            self.heard = false;
            // Reported at once, as the firmware does.
            out.extend(self.telemetry(now_ms));
        }
        let step = self.servo_rate_us_per_s * dt_s;
        for (horn, &target) in self
            .status
            .servo_us
            .iter_mut()
            .zip(&self.status.commanded_us)
        {
            *horn += (f64::from(target) - *horn).clamp(-step, step);
        }
        if !self.heard
            && self
                .last_hello_ms
                .is_none_or(|t| now_ms.wrapping_sub(t) >= HELLO_MS)
        {
            self.last_hello_ms = Some(now_ms);
            out.extend(self.hello());
        }
        if now_ms.wrapping_sub(self.last_telemetry_ms) >= TELEMETRY_DUE_MS {
            out.extend(self.telemetry(now_ms));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn telemetry_comes_at_least_every_100_ms_whatever_the_loop_period() {
        let limits = vec![
            JointLimits {
                min_us: 900,
                max_us: 2100,
                neutral_us: 1500,
            };
            2
        ];
        let mut board = EmulatedBoard::new(limits, 2860.0);
        let mut decoder = FrameDecoder::default();
        let (mut now_ms, mut last_at, mut worst) = (0u32, None::<u32>, 0u32);
        // Loop periods from 1 to 5 ms, as a busy machine schedules the emulator's thread.
        for i in 0..5000u32 {
            now_ms += 1 + (i * 7919) % 5;
            let out = board.tick(now_ms, 0.002);
            for (_, m) in decoder.push(&out).into_iter().flatten() {
                if matches!(m, Message::Telemetry(_)) {
                    if let Some(t) = last_at {
                        worst = worst.max(now_ms - t);
                    }
                    last_at = Some(now_ms);
                }
            }
        }
        assert!(worst <= TELEMETRY_MS, "a gap of {worst} ms");
        assert!(
            worst >= TELEMETRY_DUE_MS,
            "no more often than needed: {worst} ms"
        );
    }
}
