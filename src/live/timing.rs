//! Tick timing statistics: how late each tick started against its deadline.

/// Percentiles of a set of durations in microseconds.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct Percentiles {
    pub count: usize,
    pub p50_us: f64,
    pub p99_us: f64,
    pub max_us: f64,
}

impl Percentiles {
    pub fn of(values_us: &[f64]) -> Self {
        if values_us.is_empty() {
            return Self::default();
        }
        let mut v = values_us.to_vec();
        v.sort_by(f64::total_cmp);
        let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
        Self {
            count: v.len(),
            p50_us: at(0.5),
            p99_us: at(0.99),
            max_us: v[v.len() - 1],
        }
    }
}

/// Percentiles of a stream of durations without keeping them: a log-linear histogram
/// (32 buckets an octave, so a percentile is within 2.2 % of the true value, from 0.1 us to
/// over an hour) whose storage is fixed at construction. The control loop records every tick's
/// lateness into one without allocating.
#[derive(Clone, Debug)]
pub struct Histogram {
    counts: Box<[u64; HISTOGRAM_BUCKETS]>,
    count: usize,
    max_us: f64,
}

const SUB_BUCKETS: usize = 32;
const OCTAVES: usize = 36;
const HISTOGRAM_BUCKETS: usize = SUB_BUCKETS * OCTAVES;
/// The smallest duration told apart from zero.
const FLOOR_US: f64 = 0.1;

impl Default for Histogram {
    fn default() -> Self {
        Self {
            counts: Box::new([0; HISTOGRAM_BUCKETS]),
            count: 0,
            max_us: 0.0,
        }
    }
}

impl Histogram {
    fn bucket(value_us: f64) -> usize {
        // Also NaN: counted, as zero.
        if value_us.is_nan() || value_us <= FLOOR_US {
            return 0;
        }
        let octaves = (value_us / FLOOR_US).log2();
        ((octaves * SUB_BUCKETS as f64) as usize + 1).min(HISTOGRAM_BUCKETS - 1)
    }

    /// The middle of a bucket (in log terms), what a percentile in it is reported as.
    fn value(bucket: usize) -> f64 {
        if bucket == 0 {
            return 0.0;
        }
        FLOOR_US * ((bucket as f64 - 0.5) / SUB_BUCKETS as f64).exp2()
    }

    pub fn record(&mut self, value_us: f64) {
        self.counts[Self::bucket(value_us)] += 1;
        self.count += 1;
        if value_us > self.max_us {
            self.max_us = value_us;
        }
    }

    /// The largest value recorded (0 before any).
    pub fn max_us(&self) -> f64 {
        self.max_us
    }

    pub fn percentiles(&self) -> Percentiles {
        if self.count == 0 {
            return Percentiles::default();
        }
        // The same rank as `Percentiles::of`: the value at round((n - 1) q) of the sorted set.
        let at = |q: f64| {
            let rank = ((self.count - 1) as f64 * q).round() as u64;
            let mut seen = 0;
            for (bucket, &n) in self.counts.iter().enumerate() {
                seen += n;
                if seen > rank {
                    return Self::value(bucket).min(self.max_us);
                }
            }
            self.max_us
        };
        Percentiles {
            count: self.count,
            p50_us: at(0.5),
            p99_us: at(0.99),
            max_us: self.max_us,
        }
    }
}

/// Sleeps until `deadline`: the OS sleep for all but the last stretch, then a short spin, so the
/// tick starts within microseconds of its deadline rather than the scheduler's millisecond.
pub fn sleep_until(deadline: std::time::Instant) {
    const SPIN: std::time::Duration = std::time::Duration::from_micros(300);
    let now = std::time::Instant::now();
    if deadline > now + SPIN {
        std::thread::sleep(deadline - now - SPIN);
    }
    while std::time::Instant::now() < deadline {
        std::hint::spin_loop();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_of_a_known_set() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        let p = Percentiles::of(&v);
        assert_eq!(
            (p.count, p.p50_us, p.p99_us, p.max_us),
            (100, 51.0, 99.0, 100.0)
        );
    }

    #[test]
    fn the_histogram_agrees_with_the_sorted_set_within_its_resolution() {
        // Lateness-like values: mostly small, a long tail, one outlier.
        let mut seed: u64 = 7;
        let mut values = vec![];
        for i in 0..20_000 {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            let u = (seed >> 11) as f64 / (1u64 << 53) as f64;
            values.push(if i == 777 {
                11_000.0
            } else {
                2.0 + 500.0 * u.powi(8)
            });
        }
        let mut h = Histogram::default();
        values.iter().for_each(|&v| h.record(v));
        let (exact, binned) = (Percentiles::of(&values), h.percentiles());
        assert_eq!(binned.count, exact.count);
        assert_eq!(binned.max_us, exact.max_us);
        for (b, e) in [(binned.p50_us, exact.p50_us), (binned.p99_us, exact.p99_us)] {
            assert!(
                (b / e - 1.0).abs() < 0.022,
                "histogram {b} against exact {e}"
            );
        }
        assert_eq!(Histogram::default().percentiles(), Percentiles::default());
        let mut zeros = Histogram::default();
        zeros.record(0.0);
        assert_eq!(zeros.percentiles().p99_us, 0.0);
    }
}
