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
}
