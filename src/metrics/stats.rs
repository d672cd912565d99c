//! Pure statistics: mean, sample standard deviation, quartiles and box-plot whiskers.

/// Summary of a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// Number of values.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (n − 1 in the denominator; 0 for n = 1).
    pub std: f64,
    /// Minimum.
    pub min: f64,
    /// Maximum.
    pub max: f64,
}

/// Mean, sample std, min and max of `values`; None for an empty sample.
pub fn summarize(values: &[f64]) -> Option<Summary> {
    let n = values.len();
    if n == 0 {
        return None;
    }
    // Summing deviations from the first value keeps a constant sample's mean exact and loses
    // less to cancellation than a plain sum.
    let shift = values[0];
    let mean = shift + values.iter().map(|v| v - shift).sum::<f64>() / n as f64;
    let std =
        if n > 1 { (values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1) as f64).sqrt() } else { 0.0 };
    let min = values.iter().copied().fold(f64::INFINITY, f64::min);
    let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Some(Summary { n, mean, std, min, max })
}

/// Quantile `p` ∈ [0, 1] of sorted `values` with linear interpolation between order
/// statistics (type 7, the default of R and NumPy).
pub fn quantile_sorted(sorted: &[f64], p: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * p;
    let (lo, frac) = (h.floor() as usize, h - h.floor());
    if lo + 1 < sorted.len() {
        sorted[lo] + frac * (sorted[lo + 1] - sorted[lo])
    } else {
        sorted[lo]
    }
}

/// Box-plot statistics: quartiles, whiskers at the most extreme data within 1.5 IQR of the
/// box (never inside the box: a whisker with no datum between the quartile and its fence ends
/// at the quartile, as in matplotlib), and the outliers beyond the fences.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxStats {
    /// First quartile.
    pub q1: f64,
    /// Median.
    pub median: f64,
    /// Third quartile.
    pub q3: f64,
    /// Lowest datum ≥ q1 − 1.5 IQR, or q1 if that datum lies above q1.
    pub whisker_lo: f64,
    /// Highest datum ≤ q3 + 1.5 IQR, or q3 if that datum lies below q3.
    pub whisker_hi: f64,
    /// Data beyond q1 − 1.5 IQR or q3 + 1.5 IQR, ascending.
    pub outliers: Vec<f64>,
}

/// Box-plot statistics of `values`; None for an empty sample.
pub fn box_stats(values: &[f64]) -> Option<BoxStats> {
    if values.is_empty() {
        return None;
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let (q1, median, q3) =
        (quantile_sorted(&sorted, 0.25), quantile_sorted(&sorted, 0.5), quantile_sorted(&sorted, 0.75));
    let iqr = q3 - q1;
    let (lo_fence, hi_fence) = (q1 - 1.5 * iqr, q3 + 1.5 * iqr);
    let whisker_lo = sorted.iter().copied().find(|v| *v >= lo_fence).unwrap_or(q1).min(q1);
    let whisker_hi = sorted.iter().rev().copied().find(|v| *v <= hi_fence).unwrap_or(q3).max(q3);
    let outliers = sorted.iter().copied().filter(|v| *v < lo_fence || *v > hi_fence).collect();
    Some(BoxStats { q1, median, q3, whisker_lo, whisker_hi, outliers })
}

/// Percentile-bootstrap confidence intervals of the mean (Efron & Tibshirani 1993, ch. 13):
/// `resamples` resamples of size n drawn with replacement, their means sorted, the interval
/// between the (1 − level)/2 and (1 + level)/2 quantiles (type 7). The resample indices come
/// from SplitMix64 seeded with `seed` and depend on n only, so every sample of one size is
/// resampled with the same indices: reproducible by hand, and paired across the samples.
#[derive(Debug, Clone)]
pub struct Bootstrap {
    resamples: usize,
    level: f64,
    seed: u64,
    indices: std::collections::HashMap<usize, Vec<u32>>,
}

/// Most resample indices a [`Bootstrap`] keeps, over all sample sizes (16 MB of `u32`): a
/// table for a sample size is cached while it fits, and drawn afresh for every sample beyond
/// (the same indices either way), so a report's memory does not grow with the batch.
const BOOTSTRAP_CACHE: usize = 1 << 22;

impl Bootstrap {
    /// A bootstrap of `resamples` ≥ 1 resamples at confidence `level` ∈ (0, 1).
    pub fn new(resamples: usize, level: f64, seed: u64) -> Self {
        assert!(resamples >= 1 && level > 0.0 && level < 1.0, "resamples >= 1 and 0 < level < 1");
        Bootstrap { resamples, level, seed, indices: Default::default() }
    }

    /// The resample indices for samples of size `n`, resample after resample.
    fn draw(seed: u64, resamples: usize, n: usize) -> impl Iterator<Item = u32> {
        let mut rng = crate::rng::Rng::new(seed);
        // Lemire's multiply-shift maps 64 random bits onto 0..n without a division.
        (0..resamples * n).map(move |_| ((rng.next_u64() as u128 * n as u128) >> 64) as u32)
    }

    /// The interval (lo, hi) for the mean of `values`; None for an empty sample.
    pub fn mean_ci(&mut self, values: &[f64]) -> Option<(f64, f64)> {
        let n = values.len();
        if n == 0 {
            return None;
        }
        let (r, seed) = (self.resamples, self.seed);
        let shift = values[0];
        let mean_of = |idx: &[u32]| shift + idx.iter().map(|&i| values[i as usize] - shift).sum::<f64>() / n as f64;
        let mut means = Vec::with_capacity(r);
        let cached: usize = self.indices.values().map(Vec::len).sum();
        if self.indices.contains_key(&n) || cached + r * n <= BOOTSTRAP_CACHE {
            let table = self.indices.entry(n).or_insert_with(|| Self::draw(seed, r, n).collect());
            means.extend(table.chunks_exact(n).map(mean_of));
        } else {
            let (mut draw, mut buf) = (Self::draw(seed, r, n), Vec::with_capacity(n));
            for _ in 0..r {
                buf.clear();
                buf.extend(draw.by_ref().take(n));
                means.push(mean_of(&buf));
            }
        }
        means.sort_by(f64::total_cmp);
        let tail = (1.0 - self.level) / 2.0;
        Some((quantile_sorted(&means, tail), quantile_sorted(&means, 1.0 - tail)))
    }
}

/// Mean, std, median, min, max and a bootstrap interval of the mean of one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleStats {
    /// Mean, sample std, min, max.
    pub summary: Summary,
    /// Median (type 7).
    pub median: f64,
    /// Confidence interval of the mean (lower, upper).
    pub mean_ci: (f64, f64),
}

/// [`SampleStats`] of `values`; None for an empty sample.
pub fn sample_stats(values: &[f64], bootstrap: &mut Bootstrap) -> Option<SampleStats> {
    let summary = summarize(values)?;
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let mean_ci = bootstrap.mean_ci(values)?;
    Some(SampleStats { summary, median: quantile_sorted(&sorted, 0.5), mean_ci })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Beyond the cache's budget the resample indices are drawn afresh: the same interval as a
    /// cached table gives, and the cache stays within its budget whatever the sample sizes.
    #[test]
    fn the_bootstrap_cache_is_bounded_and_changes_no_interval() {
        let sample = |n: usize| (0..n).map(|i| ((i * 7919) % 1000) as f64 / 37.0).collect::<Vec<f64>>();
        let mut filled = Bootstrap::new(10_000, 0.95, 42);
        for n in [300, 350, 400] {
            filled.mean_ci(&sample(n));
        }
        let cached: usize = filled.indices.values().map(Vec::len).sum();
        assert!(cached <= BOOTSTRAP_CACHE && !filled.indices.contains_key(&400), "{cached}");
        let mut fresh = Bootstrap::new(10_000, 0.95, 42);
        for n in [400, 120, 7] {
            let (streamed, table) = (filled.mean_ci(&sample(n)), fresh.mean_ci(&sample(n)));
            assert_eq!(streamed, table, "n = {n}");
        }
        assert!(fresh.indices.contains_key(&400), "a fresh bootstrap caches it");
    }
}
