//! Paired comparisons of two approaches over the tasks both ran: the mean difference with a
//! bootstrap interval, the Wilcoxon signed-rank test and the share of tasks on which the
//! first is better. Pure functions.

use super::stats::Bootstrap;

/// Which way a metric is better.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Better {
    /// Smaller values are better (times, idle share, stops, zone sizes, stop torques).
    Lower,
    /// Larger values are better (concurrent activity, clearance).
    Higher,
}

/// Below this many pairs no interval and no test are given (a bootstrap of four values is
/// not an interval worth printing; the signed-rank test cannot reach p < 0.05 before n = 6).
pub const MIN_PAIRS: usize = 5;

/// The paired comparison of a first sample with a second, value by value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairedStats {
    /// Number of pairs.
    pub n: usize,
    /// Mean of first − second (None without pairs).
    pub mean_diff: Option<f64>,
    /// Bootstrap interval of the mean difference (None below [`MIN_PAIRS`]).
    pub ci: Option<(f64, f64)>,
    /// Two-sided p-value of the Wilcoxon signed-rank test (None below [`MIN_PAIRS`], or when
    /// every difference is zero).
    pub p_wilcoxon: Option<f64>,
    /// Share of pairs on which the first is strictly better.
    pub first_better: f64,
    /// Share of pairs with equal values.
    pub equal: f64,
}

/// Compares `first` with `second` pair by pair (equal lengths).
pub fn paired_stats(first: &[f64], second: &[f64], better: Better, bootstrap: &mut Bootstrap) -> PairedStats {
    assert_eq!(first.len(), second.len(), "paired samples have equal lengths");
    let diffs: Vec<f64> = first.iter().zip(second).map(|(a, b)| a - b).collect();
    let n = diffs.len();
    let share = |k: usize| if n > 0 { k as f64 / n as f64 } else { 0.0 };
    let wins = diffs.iter().filter(|d| if better == Better::Lower { **d < 0.0 } else { **d > 0.0 }).count();
    let equal = diffs.iter().filter(|d| **d == 0.0).count();
    PairedStats {
        n,
        mean_diff: (n > 0).then(|| diffs.iter().sum::<f64>() / n as f64),
        ci: if n >= MIN_PAIRS { bootstrap.mean_ci(&diffs) } else { None },
        p_wilcoxon: if n >= MIN_PAIRS { wilcoxon_signed_rank(&diffs) } else { None },
        first_better: share(wins),
        equal: share(equal),
    }
}

/// Two-sided p-value of the Wilcoxon signed-rank test that the differences are symmetric
/// about zero. Zero differences are dropped (Wilcoxon's convention) and tied magnitudes get
/// their average rank. Without ties and with at most 30 non-zero differences the p-value is
/// exact (the null distribution of W+ by counting); otherwise the normal approximation with
/// the tie correction of the variance and a continuity correction. None when every
/// difference is zero.
pub fn wilcoxon_signed_rank(diffs: &[f64]) -> Option<f64> {
    let mut d: Vec<f64> = diffs.iter().copied().filter(|x| *x != 0.0).collect();
    let n = d.len();
    if n == 0 {
        return None;
    }
    d.sort_by(|a, b| a.abs().total_cmp(&b.abs()));
    // Average ranks (1-based) over runs of equal magnitude; t³ − t summed for the variance.
    let mut ranks = vec![0.0; n];
    let (mut i, mut tie_term, mut ties) = (0, 0.0, false);
    while i < n {
        let mut j = i;
        while j + 1 < n && d[j + 1].abs() == d[i].abs() {
            j += 1;
        }
        let t = (j - i + 1) as f64;
        ties |= t > 1.0;
        tie_term += t * t * t - t;
        for r in &mut ranks[i..=j] {
            *r = (i + j) as f64 / 2.0 + 1.0;
        }
        i = j + 1;
    }
    let w_plus: f64 = d.iter().zip(&ranks).filter(|(x, _)| **x > 0.0).map(|(_, r)| r).sum();
    let total = (n * (n + 1)) as f64 / 2.0;
    if !ties && n <= 30 {
        // counts[w] = number of sign assignments with W+ = w (subsets of 1..n summing to w).
        let max = n * (n + 1) / 2;
        let mut counts = vec![0.0f64; max + 1];
        counts[0] = 1.0;
        for r in 1..=n {
            for w in (r..=max).rev() {
                counts[w] += counts[w - r];
            }
        }
        let all = 2f64.powi(n as i32);
        let w = w_plus.round() as usize;
        let lower: f64 = counts[..=w].iter().sum::<f64>() / all;
        let upper: f64 = counts[w..].iter().sum::<f64>() / all;
        return Some((2.0 * lower.min(upper)).min(1.0));
    }
    let mean = total / 2.0;
    let var = (n * (n + 1) * (2 * n + 1)) as f64 / 24.0 - tie_term / 48.0;
    if var <= 0.0 {
        return Some(1.0);
    }
    let z = ((w_plus - mean).abs() - 0.5).max(0.0) / var.sqrt();
    Some((2.0 * normal_upper_tail(z)).min(1.0))
}

/// P(Z > z) for a standard normal Z (z ≥ 0), from the complementary error function.
fn normal_upper_tail(z: f64) -> f64 {
    0.5 * erfc(z / std::f64::consts::SQRT_2)
}

/// Complementary error function for x ≥ 0 (Numerical Recipes' Chebyshev fit, relative error
/// below 1.2e-7).
fn erfc(x: f64) -> f64 {
    let t = 1.0 / (1.0 + 0.5 * x);
    let poly = -x * x - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98 + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    t * poly.exp()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_p_values_match_the_textbook_critical_value() {
        // n = 10, two-sided α = 0.05: the table's critical W is 8 (p = 50/1024 = 0.0488);
        // W = 9 is not significant (66/1024 = 0.0645).
        let with_w = |w: usize| -> Vec<f64> {
            // Magnitudes 1..10 (their own ranks), positive where they make W+ = w: {8} or {1, 8}.
            (1..=10)
                .map(|r| if (w == 8 && r == 8) || (w == 9 && (r == 1 || r == 8)) { r as f64 } else { -(r as f64) })
                .collect()
        };
        assert!((wilcoxon_signed_rank(&with_w(8)).unwrap() - 50.0 / 1024.0).abs() < 1e-12);
        assert!((wilcoxon_signed_rank(&with_w(9)).unwrap() - 66.0 / 1024.0).abs() < 1e-12);
        // Symmetric in the sign of every difference.
        let flipped: Vec<f64> = with_w(8).iter().map(|x| -x).collect();
        assert_eq!(wilcoxon_signed_rank(&flipped), wilcoxon_signed_rank(&with_w(8)));
    }

    #[test]
    fn ties_zeros_and_tiny_samples_are_handled() {
        // All zero: no test. Zeros are dropped before ranking.
        assert_eq!(wilcoxon_signed_rank(&[0.0, 0.0, 0.0]), None);
        assert_eq!(wilcoxon_signed_rank(&[0.0, 1.0, -2.0]), wilcoxon_signed_rank(&[1.0, -2.0]));
        // Tied magnitudes: the normal approximation with the tie correction. Twelve equal
        // positive differences: W+ = 78, mean 39, var = 12·13·25/24 − (12³ − 12)/48 = 126.75.
        let z = (39.0f64 - 0.5) / 126.75f64.sqrt();
        let p = wilcoxon_signed_rank(&[1.0; 12]).unwrap();
        assert!((p - 2.0 * normal_upper_tail(z)).abs() < 1e-15 && p < 0.001, "{p}");
        // The normal tail against known values: P(Z > 1.959964) = 0.025, P(Z > 0) = 0.5.
        assert!((normal_upper_tail(1.959_964) - 0.025).abs() < 1e-7);
        assert!((normal_upper_tail(0.0) - 0.5).abs() < 1e-7);
        // Fewer than five pairs: the mean difference, no interval, no test.
        let mut b = Bootstrap::new(1000, 0.95, 1);
        let s = paired_stats(&[1.0, 2.0, 3.0], &[2.0, 2.0, 5.0], Better::Lower, &mut b);
        assert_eq!((s.n, s.ci, s.p_wilcoxon), (3, None, None));
        assert_eq!(s.mean_diff, Some(-1.0));
        assert!((s.first_better - 2.0 / 3.0).abs() < 1e-15 && (s.equal - 1.0 / 3.0).abs() < 1e-15);
    }

    #[test]
    fn the_interval_is_the_seeded_bootstrap_of_the_differences() {
        let first: Vec<f64> = (0..40).map(|i| 10.0 + (i as f64 * 0.37).sin()).collect();
        let second: Vec<f64> = first.iter().enumerate().map(|(i, x)| x + 0.2 + 0.05 * (i % 3) as f64).collect();
        let diffs: Vec<f64> = first.iter().zip(&second).map(|(a, b)| a - b).collect();
        let s = paired_stats(&first, &second, Better::Lower, &mut Bootstrap::new(10_000, 0.95, 2022));
        assert_eq!(s.ci, Bootstrap::new(10_000, 0.95, 2022).mean_ci(&diffs));
        let (lo, hi) = s.ci.unwrap();
        assert!(lo < s.mean_diff.unwrap() && s.mean_diff.unwrap() < hi && hi < 0.0, "{s:?}");
        assert_eq!(s.first_better, 1.0);
        // Higher-is-better reverses who wins.
        let h = paired_stats(&first, &second, Better::Higher, &mut Bootstrap::new(10_000, 0.95, 2022));
        assert_eq!(h.first_better, 0.0);
        assert!(s.p_wilcoxon.unwrap() < 1e-6);
    }
}
