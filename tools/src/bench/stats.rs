//! Summary statistics of benchmark cases: medians and percentiles by linear interpolation,
//! means and ratios of means with 95% percentile bootstrap intervals (cases resampled with
//! replacement, [`DRAWS`] draws, a fixed seed, so a table is reproducible).

use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};

/// Bootstrap resamples per interval.
pub const DRAWS: usize = 10_000;

/// Median and 90th percentile of the finite values, each interpolated linearly between the
/// two nearest order statistics (so the median of an even count is the mean of the middle
/// two).
pub fn median_p90(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let mut v: Vec<f64> = v.filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    v.sort_by(f64::total_cmp);
    (quantile(&v, 0.5), quantile(&v, 0.9))
}

/// The `q` quantile of sorted, non-empty `v`, interpolated linearly.
fn quantile(v: &[f64], q: f64) -> f64 {
    let x = (v.len() - 1) as f64 * q;
    let (lo, hi) = (x.floor() as usize, x.ceil() as usize);
    v[lo] + (v[hi] - v[lo]) * (x - lo as f64)
}

/// Mean of the finite values; NaN when there are none.
pub fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let v: Vec<f64> = v.filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// A statistic and its 95% bootstrap interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// The statistic of the sample itself.
    pub value: f64,
    /// 2.5th percentile of the resampled statistic.
    pub lo: f64,
    /// 97.5th percentile of the resampled statistic.
    pub hi: f64,
}

impl std::fmt::Display for Estimate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let p = f.precision().unwrap_or(3);
        write!(f, "{:.p$} [{:.p$}, {:.p$}]", self.value, self.lo, self.hi)
    }
}

/// `stat` of `items` and its 95% percentile bootstrap interval; NaN when `items` is empty.
fn bootstrap<T>(items: &[T], stat: impl Fn(&[&T]) -> f64) -> Estimate {
    let all: Vec<&T> = items.iter().collect();
    let value = stat(&all);
    if items.is_empty() {
        return Estimate {
            value,
            lo: f64::NAN,
            hi: f64::NAN,
        };
    }
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut draws: Vec<f64> = (0..DRAWS)
        .map(|_| {
            let sample: Vec<&T> = (0..items.len())
                .map(|_| all[(rng.next_u64() % items.len() as u64) as usize])
                .collect();
            stat(&sample)
        })
        .filter(|x| !x.is_nan())
        .collect();
    draws.sort_by(f64::total_cmp);
    if draws.is_empty() {
        return Estimate {
            value,
            lo: f64::NAN,
            hi: f64::NAN,
        };
    }
    Estimate {
        value,
        lo: quantile(&draws, 0.025),
        hi: quantile(&draws, 0.975),
    }
}

/// Mean of the finite values with its 95% bootstrap interval.
pub fn mean_ci(v: impl Iterator<Item = f64>) -> Estimate {
    let v: Vec<f64> = v.filter(|x| x.is_finite()).collect();
    bootstrap(&v, |s| mean(s.iter().map(|x| **x)))
}

/// Ratio of means sum(a) / sum(b) over pairs (a, b), with its 95% interval from resampling
/// the pairs (a paired comparison: each pair is the same case in two modes).
pub fn ratio_of_means_ci(pairs: &[(f64, f64)]) -> Estimate {
    bootstrap(pairs, |s| {
        let (a, b) = s.iter().fold((0.0, 0.0), |(a, b), p| (a + p.0, b + p.1));
        if b == 0.0 {
            f64::NAN
        } else {
            a / b
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_an_even_count_is_the_mean_of_the_middle_two() {
        let (m, p) = median_p90([4.0, 1.0, 3.0, 2.0].into_iter());
        assert_eq!(m, 2.5);
        // 90th percentile at rank 0.9 x 3 = 2.7: 3 + 0.7 x (4 - 3).
        assert!((p - 3.7).abs() < 1e-12);
        let (m, _) = median_p90([5.0, f64::NAN, 1.0, 3.0].into_iter());
        assert_eq!(m, 3.0);
        assert!(median_p90(std::iter::empty()).0.is_nan());
    }

    #[test]
    fn the_mean_interval_covers_the_mean_and_narrows_like_one_over_root_n() {
        // A deterministic sample with standard deviation ~0.289 (uniform on [0, 1)).
        let sample = |n: usize| (0..n).map(move |i| ((i * 7919) % n) as f64 / n as f64);
        let small = mean_ci(sample(100));
        let large = mean_ci(sample(1600));
        for e in [small, large] {
            assert!(e.lo < e.value && e.value < e.hi, "{e}");
        }
        // Normal theory: half width 1.96 x 0.289 / sqrt(n) = 0.0566 at n = 100.
        let half = (small.hi - small.lo) / 2.0;
        assert!((half - 0.0566).abs() < 0.01, "half width {half}");
        let shrink = (small.hi - small.lo) / (large.hi - large.lo);
        assert!(
            (shrink - 4.0).abs() < 0.8,
            "16x the cases, interval / {shrink}"
        );
    }

    #[test]
    fn a_ratio_of_identical_pairs_is_one_with_no_spread() {
        let pairs: Vec<(f64, f64)> = (1..=20).map(|i| (i as f64, i as f64)).collect();
        let e = ratio_of_means_ci(&pairs);
        assert_eq!((e.value, e.lo, e.hi), (1.0, 1.0, 1.0));
        let halved: Vec<(f64, f64)> = pairs.iter().map(|p| (p.0 / 2.0, p.1)).collect();
        let e = ratio_of_means_ci(&halved);
        assert!((e.value - 0.5).abs() < 1e-12 && (e.hi - e.lo) < 1e-12);
        assert!(ratio_of_means_ci(&[]).lo.is_nan());
    }
}
