//! Statistics: summary.csv against a hand-computed example, box-plot statistics by property.

use proptest::prelude::*;
use safezones::metrics::stats::{box_stats, quantile_sorted, summarize};
use safezones::report::csv::{RunRow, METRIC_COLUMNS};
use safezones::report::table::{summarize_runs, summary_text};

fn row(sim: usize, approach: &str, status: &str, t_time: Option<f64>, stops: f64) -> RunRow {
    let mut values = vec![None; METRIC_COLUMNS.len()];
    values[0] = t_time;
    values[3] = Some(stops);
    RunRow { sim, approach: approach.into(), strategy: "optimal".into(), seed: 7, status: status.into(), values }
}

#[test]
fn summary_matches_a_hand_computed_example() {
    // T-TIME 10, 12, 14 (and a timeout that must not count): mean 12, sample std 2.
    let rows = vec![
        row(0, "1", "ok", Some(10.0), 0.0),
        row(1, "1", "ok", Some(12.0), 2.0),
        row(2, "1", "ok", Some(14.0), 4.0),
        row(3, "1", "timeout", None, 9.0),
    ];
    let text = summary_text(&summarize_runs(&rows, &["1".to_string()]));
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "approach,metric,n,mean,std,min,max");
    assert_eq!(lines[1], "1,t_time_s,3,12,2,10,14");
    assert!(lines.contains(&"1,r_stops,3,2,2,0,4"), "{text}");
    assert!(lines.contains(&"1,c_act_ws_pct,0,,,,"), "a metric without values: {text}");
    let s = summarize(&[1.0, 2.0, 3.0, 4.0]).unwrap();
    assert_eq!((s.n, s.mean, s.min, s.max), (4, 2.5, 1.0, 4.0));
    assert!((s.std - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
}

#[test]
fn a_constant_sample_has_exactly_that_mean_and_no_spread() {
    let r = 0.085 + (2.0 + 1.7) * (0.005 + 0.4);
    let s = summarize(&vec![r; 100]).unwrap();
    assert_eq!((s.mean, s.std, s.min, s.max), (r, 0.0, r, r));
}

#[test]
fn quartiles_follow_linear_interpolation() {
    let sorted = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 100.0];
    assert_eq!(quantile_sorted(&sorted, 0.25), 3.25);
    assert_eq!(quantile_sorted(&sorted, 0.5), 5.5);
    assert_eq!(quantile_sorted(&sorted, 0.75), 7.75);
    let b = box_stats(&sorted).unwrap();
    // Fence 7.75 + 1.5·4.5 = 14.5: 100 is an outlier and the upper whisker stops at 9.
    assert_eq!(b.whisker_hi, 9.0);
    assert_eq!(b.outliers, vec![100.0]);
    assert_eq!(b.whisker_lo, 1.0);
}

#[test]
fn whiskers_never_end_inside_the_box() {
    // Found by the property test: no datum between q3 = 20.9 and its fence, so the highest
    // datum within the fence (0) lies below q3; the whisker must stop at q3, not inside the box.
    let b = box_stats(&[0.0, 0.0, 0.0, 83.62844259860472]).unwrap();
    assert_eq!(b.q3, 0.25 * 83.62844259860472);
    assert_eq!(b.whisker_hi, b.q3);
    assert_eq!(b.outliers, vec![83.62844259860472]);
}

proptest! {
    #[test]
    fn box_stats_are_consistent(values in prop::collection::vec(-1e3..1e3f64, 1..200)) {
        let b = box_stats(&values).unwrap();
        let (min, max) = values.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, c), v| (a.min(*v), c.max(*v)));
        prop_assert!(min <= b.q1 && b.q1 <= b.median && b.median <= b.q3 && b.q3 <= max);
        let iqr = b.q3 - b.q1;
        prop_assert!(b.whisker_lo >= b.q1 - 1.5 * iqr - 1e-9 && b.whisker_lo <= b.q1 + 1e-9);
        prop_assert!(b.whisker_hi <= b.q3 + 1.5 * iqr + 1e-9 && b.whisker_hi >= b.q3 - 1e-9);
        prop_assert!(values.contains(&b.whisker_lo) || b.whisker_lo == b.q1, "a whisker ends on a datum or at the box");
        prop_assert!(values.contains(&b.whisker_hi) || b.whisker_hi == b.q3, "a whisker ends on a datum or at the box");
        let inside = values.iter().filter(|v| **v >= b.whisker_lo && **v <= b.whisker_hi).count();
        prop_assert_eq!(inside + b.outliers.len(), values.len());
        prop_assert!(b.outliers.iter().all(|v| *v < b.q1 - 1.5 * iqr || *v > b.q3 + 1.5 * iqr));
        let s = summarize(&values).unwrap();
        prop_assert!(s.min <= s.mean + 1e-9 && s.mean <= s.max + 1e-9 && s.std >= 0.0);
    }
}
