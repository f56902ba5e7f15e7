//! Servo pulses from pin edges: a pulse is the time a pin stays high, the frame period the time
//! from one rising edge to the next, both in simulated time.

use super::cycles_to_ns;

/// One pulse seen at a servo pin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pulse {
    /// 0 for pin 9 (joint 1), 1 for pin 10 (joint 2).
    pub pin: usize,
    /// The rising edge, in simulated nanoseconds since power-on.
    pub start_ns: u64,
    pub width_us: f64,
    /// From the previous rising edge on this pin; none for the first pulse after a reset.
    pub period_us: Option<f64>,
}

#[derive(Default)]
pub struct PinMeter {
    high_since: [Option<u64>; 2],
    last_rise: [Option<u64>; 2],
}

impl PinMeter {
    /// A pin changed level at `cycle`; returns the pulse that a falling edge ends.
    pub fn edge(&mut self, pin: usize, cycle: u64, high: bool) -> Option<Pulse> {
        if high {
            if self.high_since[pin].is_none() {
                self.high_since[pin] = Some(cycle);
            }
            return None;
        }
        let rise = self.high_since[pin].take()?;
        let period_us = self.last_rise[pin].map(|r| (rise - r) as f64 / 16.0);
        self.last_rise[pin] = Some(rise);
        Some(Pulse {
            pin,
            start_ns: cycles_to_ns(rise),
            width_us: (cycle - rise) as f64 / 16.0,
            period_us,
        })
    }

    /// The board restarted: its pins float until the firmware drives them again.
    pub fn reset(&mut self) {
        *self = Self::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn widths_and_periods_come_from_the_edges() {
        let mut m = PinMeter::default();
        // Low at power-on, then a 1500 us pulse every 20 ms.
        assert_eq!(m.edge(0, 100, false), None);
        assert_eq!(m.edge(0, 1000, true), None);
        let p = m.edge(0, 1000 + 24_000, false).unwrap();
        assert_eq!((p.width_us, p.period_us), (1500.0, None));
        m.edge(0, 1000 + 320_000, true);
        let p = m.edge(0, 1000 + 320_000 + 16_000, false).unwrap();
        assert_eq!((p.width_us, p.period_us), (1000.0, Some(20_000.0)));
        assert_eq!(p.start_ns, (1000 + 320_000) * 125 / 2);
        // The other pin is measured on its own.
        assert_eq!(m.edge(1, 5, false), None);
        m.reset();
        m.edge(0, 2_000_000, true);
        assert_eq!(m.edge(0, 2_000_016, false).unwrap().period_us, None);
    }
}
