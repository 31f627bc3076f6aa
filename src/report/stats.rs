//! Summary statistics of samples (frame times, FLIP values), with one definition each, used
//! by every bench and by `fly`'s report: a "p95" means the same in `report.json` and in any
//! `bench …` JSON.

/// The `p`-th percentile (0–100) by nearest rank: the smallest sample such that at least
/// `p` % of the samples are at or below it, i.e. `sorted[⌈p/100 · n⌉ − 1]` (the minimum for
/// `p` = 0, the maximum for 100). NaN for no samples. The samples need not be sorted.
pub fn percentile(samples: &[f64], p: f64) -> f64 {
    let mut s = samples.to_vec();
    s.sort_by(f64::total_cmp);
    percentile_sorted(&s, p)
}

/// [`percentile`] of samples already sorted ascending.
pub fn percentile_sorted(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let k = ((p.clamp(0.0, 100.0) / 100.0) * sorted.len() as f64).ceil() as usize;
    sorted[k.clamp(1, sorted.len()) - 1]
}

/// The median: the 50th [`percentile`] (for an even count, the lower of the two middle
/// samples: always a value that was measured).
pub fn median(samples: &[f64]) -> f64 {
    percentile(samples, 50.0)
}

/// The arithmetic mean; NaN for no samples.
pub fn mean(samples: &[f64]) -> f64 {
    if samples.is_empty() { f64::NAN } else { samples.iter().sum::<f64>() / samples.len() as f64 }
}

/// The largest sample; NaN for no samples.
pub fn max(samples: &[f64]) -> f64 {
    samples.iter().copied().reduce(f64::max).unwrap_or(f64::NAN)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_percentiles() {
        let v: Vec<f64> = (1..=20).map(f64::from).rev().collect();
        assert_eq!(percentile(&v, 95.0), 19.0);
        assert_eq!(percentile(&v, 100.0), 20.0);
        assert_eq!(percentile(&v, 0.0), 1.0);
        assert_eq!(percentile(&v, 5.0), 1.0);
        assert_eq!(percentile(&v, 5.1), 2.0);
        assert_eq!(median(&v), 10.0);
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0]), 4.0);
        assert!(median(&[]).is_nan() && mean(&[]).is_nan() && max(&[]).is_nan());
        assert_eq!(mean(&[1.0, 2.0, 6.0]), 3.0);
        assert_eq!(max(&[1.0, 7.0, 6.0]), 7.0);
    }

    #[test]
    fn the_99th_of_120_frames_is_the_second_largest() {
        // fly's default walk: p99 of 120 frames is not the maximum.
        let v: Vec<f64> = (0..120).map(f64::from).collect();
        assert_eq!(percentile(&v, 99.0), 118.0);
        assert_eq!(percentile(&v, 95.0), 113.0);
    }
}
