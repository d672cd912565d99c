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
