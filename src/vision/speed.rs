//! The measured fish's speed from its head's positions over the last frames.

use std::collections::VecDeque;

/// The head's speed from the poses of the last frames: over at least a tenth of a second (a
/// frame's noise over 33 ms would be most of it), from found frames only. A lost frame starts
/// it again: a speed across a gap is a guess.
#[derive(Clone, Debug, Default)]
pub struct SpeedOverFrames {
    recent: VecDeque<(f64, [f64; 2])>,
}

impl SpeedOverFrames {
    /// The shortest span a speed is measured over, s.
    pub const SPAN_S: f64 = 0.1;

    /// The frame at `time_s` with the head at `head_m` (none: lost); the speed, once known.
    pub fn push(&mut self, time_s: f64, head_m: Option<[f64; 2]>) -> Option<f64> {
        let Some(head) = head_m else {
            self.recent.clear();
            return None;
        };
        self.recent.push_back((time_s, head));
        while self
            .recent
            .get(1)
            .is_some_and(|(t, _)| time_s - t >= Self::SPAN_S)
        {
            self.recent.pop_front();
        }
        let (t0, p0) = *self.recent.front()?;
        let dt = time_s - t0;
        (dt >= Self::SPAN_S * 0.99)
            .then(|| ((head[0] - p0[0]).powi(2) + (head[1] - p0[1]).powi(2)).sqrt() / dt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_steady_swim_gives_its_speed_once_a_tenth_of_a_second_is_seen() {
        let mut s = SpeedOverFrames::default();
        let mut last = None;
        for i in 0..10 {
            let t = f64::from(i) / 30.0;
            last = s.push(t, Some([0.3 * t, 0.4 * t]));
            if i < 3 {
                assert_eq!(last, None, "frame {i}");
            }
        }
        assert!((last.unwrap() - 0.5).abs() < 1e-9);
        assert_eq!(s.push(0.4, None), None);
        assert_eq!(
            s.push(0.43, Some([0.0, 0.0])),
            None,
            "a lost frame starts again"
        );
    }
}
