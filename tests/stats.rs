//! Statistics: summary.csv against a hand-computed example, box-plot statistics by property,
//! the bootstrap interval against an independent computation, and sweep.csv cells.
mod common;

use proptest::prelude::*;
use safezones::metrics::stats::{box_stats, quantile_sorted, sample_stats, summarize, Bootstrap};
use safezones::metrics::{Metric, N_METRICS};
use safezones::report::csv::RunRow;
use safezones::report::table::{summarize_runs, summary_text};
use safezones::safety::pfl::Gate;

fn row(sim: usize, approach: &str, status: &str, t_time: Option<f64>, stops: f64) -> RunRow {
    let mut row = RunRow {
        sim,
        approach: approach.into(),
        strategy: "optimal".into(),
        seed: 7,
        status: safezones::sim::RunStatus::parse(status).unwrap(),
        fault: (status == "fault").then_some((safezones::sim::FaultReason::JointVelocity, 2, 1.5)),
        diverged_cause: (status == "diverged").then(|| "test".to_string()),
        values: vec![None; N_METRICS],
    };
    row.set(Metric::TTime, t_time);
    row.set(Metric::RStops, Some(stops));
    row
}

#[test]
fn summary_matches_a_hand_computed_example() {
    // T-TIME 10, 12, 14 (and a timeout and a fault that must not count): mean 12, sample std 2.
    let rows = vec![
        row(0, "1", "ok", Some(10.0), 0.0),
        row(1, "1", "ok", Some(12.0), 2.0),
        row(2, "1", "ok", Some(14.0), 4.0),
        row(3, "1", "timeout", None, 9.0),
        row(4, "1", "fault", Some(30.0), 9.0),
    ];
    let text = summary_text(&summarize_runs(&rows, &["1".to_string()]));
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "approach,metric,runs,timeout,diverged,fault,n,mean,std,min,max");
    assert_eq!(lines[1], "1,t_time_s,5,1,0,1,3,12,2,10,14");
    assert!(lines.contains(&"1,r_stops,5,1,0,1,3,2,2,0,4"), "{text}");
    assert!(lines.contains(&"1,c_act_ws_pct,5,1,0,1,0,,,,"), "a metric without values: {text}");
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
        prop_assert!(s.min <= s.mean + 1e-9 && s.mean <= s.max + 1e-9);
        // The sample std from its definition, written out here.
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let var = if values.len() > 1 { values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0) } else { 0.0 };
        prop_assert!((s.std - var.sqrt()).abs() <= 1e-9 * (1.0 + var.sqrt()), "std {} vs {}", s.std, var.sqrt());
    }
}

/// The percentile bootstrap written out independently: SplitMix64 from `seed` (the tests' own
/// copy), indices by multiply-shift, plain means, type-7 quantiles.
fn bootstrap_by_hand(values: &[f64], resamples: usize, level: f64, seed: u64) -> (f64, f64) {
    let n = values.len();
    let mut rng = common::Rng(seed);
    let mut means: Vec<f64> = (0..resamples)
        .map(|_| {
            let sum: f64 = (0..n).map(|_| values[((rng.next_u64() as u128 * n as u128) >> 64) as usize]).sum();
            sum / n as f64
        })
        .collect();
    means.sort_by(f64::total_cmp);
    let q = |p: f64| {
        let h = (resamples - 1) as f64 * p;
        let lo = h.floor() as usize;
        means[lo] + (h - h.floor()) * (means[(lo + 1).min(resamples - 1)] - means[lo])
    };
    let tail = (1.0 - level) / 2.0;
    (q(tail), q(1.0 - tail))
}

#[test]
fn the_bootstrap_interval_is_reproducible_from_its_seed() {
    let sample = [10.2, 11.7, 9.9, 14.1, 10.0, 12.5, 10.4, 18.3, 10.1, 11.0];
    let mut b = Bootstrap::new(10_000, 0.95, 2022);
    let (lo, hi) = b.mean_ci(&sample).unwrap();
    let (lo_ref, hi_ref) = bootstrap_by_hand(&sample, 10_000, 0.95, 2022);
    assert!((lo - lo_ref).abs() < 1e-12 && (hi - hi_ref).abs() < 1e-12, "({lo}, {hi}) vs ({lo_ref}, {hi_ref})");
    let mean = sample.iter().sum::<f64>() / 10.0;
    assert!(lo < mean && mean < hi);
    // The normal-theory interval mean ± 1.96 s/√n is [10.47, 13.17]; the skewed sample's
    // bootstrap interval is about as wide and shifted up.
    assert!(lo > 10.2 && lo < 11.2 && hi > 12.6 && hi < 13.8, "({lo}, {hi})");
    // Same seed, same interval; another seed, a slightly different one.
    assert_eq!(Bootstrap::new(10_000, 0.95, 2022).mean_ci(&sample), Some((lo, hi)));
    assert_ne!(Bootstrap::new(10_000, 0.95, 7).mean_ci(&sample), Some((lo, hi)));
    // Cached and uncached index tables give the same answer (a large n takes the uncached path).
    let big: Vec<f64> = (0..2000).map(|i| ((i * 7919) % 1000) as f64).collect();
    let (a, b2) = Bootstrap::new(10_000, 0.9, 3).mean_ci(&big).unwrap();
    let (ra, rb) = bootstrap_by_hand(&big, 10_000, 0.9, 3);
    assert!((a - ra).abs() < 1e-9 && (b2 - rb).abs() < 1e-9);
}

#[test]
fn degenerate_samples_have_degenerate_intervals() {
    let mut b = Bootstrap::new(1000, 0.95, 1);
    assert_eq!(b.mean_ci(&[]), None);
    assert_eq!(b.mean_ci(&[3.25]), Some((3.25, 3.25)));
    assert_eq!(b.mean_ci(&[1.5835; 100]), Some((1.5835, 1.5835)), "a constant sample, exactly");
    let s = sample_stats(&[1.0, 2.0, 3.0, 10.0], &mut b).unwrap();
    assert_eq!((s.summary.mean, s.median, s.summary.min, s.summary.max), (4.0, 2.5, 1.0, 10.0));
    assert!(s.mean_ci.0 >= 1.0 && s.mean_ci.1 <= 10.0 && s.mean_ci.0 < 4.0 && s.mean_ci.1 > 4.0);
}

proptest! {
    #[test]
    fn the_interval_lies_within_the_sample_range_and_holds_its_mean(
        values in proptest::collection::vec(-100.0f64..100.0, 1..60), seed in 0u64..1000
    ) {
        let (lo, hi) = Bootstrap::new(500, 0.95, seed).mean_ci(&values).unwrap();
        let s = summarize(&values).unwrap();
        let eps = 1e-9 * (1.0 + s.max.abs().max(s.min.abs()));
        prop_assert!(s.min - eps <= lo && lo <= hi && hi <= s.max + eps);
    }
}

#[test]
fn sweep_cells_take_ok_runs_and_write_one_row_per_point_and_approach() {
    use safezones::report::sweep::{sweep_cells, sweep_csv, PointRows};
    let rows_a =
        vec![row(0, "1", "ok", Some(10.0), 1.0), row(1, "1", "timeout", None, 4.0), row(0, "2", "ok", Some(11.0), 2.0)];
    let rows_b = vec![row(0, "1", "ok", Some(12.0), 3.0), row(0, "2", "ok", Some(13.0), 0.0)];
    let values_a = [toml::Value::Float(0.005), toml::Value::String("a,b".into())];
    let values_b = [toml::Value::Float(0.01), toml::Value::String("c".into())];
    let points = [
        PointRows { index: 0, values: &values_a, rows: &rows_a },
        PointRows { index: 1, values: &values_b, rows: &rows_b },
    ];
    let cells = sweep_cells(&points, &["1".to_string(), "2".to_string()]);
    assert_eq!(cells.len(), 4);
    assert_eq!((cells[0].runs, cells[0].ok), (2, 1), "the timeout counts as a run, not in the statistics");
    assert_eq!(cells[0].metric(Metric::RStops).unwrap().summary.mean, 1.0);
    assert_eq!(cells[3].metric(Metric::TTime).unwrap().summary.mean, 13.0);
    assert!(cells[0].metric(Metric::TsRms).is_none(), "no values, no statistics");
    let text = sweep_csv(&["supervisor.reaction_time_s".into(), "human.posture".into()], &cells);
    let lines: Vec<&str> = text.lines().collect();
    // Plain CSV: the header first; what the columns mean goes to the folder's README.md.
    assert!(safezones::report::sweep::sweep_csv_note().contains("10000 resamples"));
    assert!(
        lines[0].starts_with("point,supervisor.reaction_time_s,human.posture,approach,strategy,runs,ok,t_time_s_n,")
    );
    assert!(lines[1].starts_with("0,0.005,\"a,b\",1,optimal,2,1,1,10,"), "{}", lines[1]);
    assert_eq!(lines.len(), 1 + 4);
    let columns = lines[0].split(',').count();
    assert_eq!(columns, 7 + 8 * N_METRICS);
}

#[test]
fn paired_rows_difference_each_point_against_point_0_task_by_task() {
    use safezones::report::sweep::{paired_csv, paired_rows, PointRows};
    // Point 0: T-TIME 10, 11, 12 on sims 0-2; point 1: 10, 11.5, (timeout) — two pairs, diffs 0 and 0.5.
    let p0 = vec![
        row(0, "1", "ok", Some(10.0), 1.0),
        row(1, "1", "ok", Some(11.0), 2.0),
        row(2, "1", "ok", Some(12.0), 3.0),
    ];
    let p1 =
        vec![row(1, "1", "ok", Some(11.5), 2.0), row(0, "1", "ok", Some(10.0), 1.0), row(2, "1", "timeout", None, 5.0)];
    let (v0, v1) = ([toml::Value::String("rapier".into())], [toml::Value::String("native-rk4".into())]);
    let points = [PointRows { index: 0, values: &v0, rows: &p0 }, PointRows { index: 1, values: &v1, rows: &p1 }];
    let rows = paired_rows(&points, &["1".to_string()]);
    assert_eq!(rows.len(), N_METRICS, "one row per metric of point 1");
    let t = rows.iter().find(|r| r.metric == Metric::TTime).unwrap();
    assert_eq!(t.n, 2, "the timeout pairs with nothing");
    assert_eq!(t.mean_diff.unwrap().summary.mean, 0.25);
    assert_eq!(t.equal_share, 0.5);
    assert_eq!(t.abs_diff, Some((0.25, 0.45, 0.5)));
    let (lo, hi) = t.mean_diff.unwrap().mean_ci;
    assert!(lo >= 0.0 && hi <= 0.5 && lo < hi);
    let stops = rows.iter().find(|r| r.metric == Metric::RStops).unwrap();
    assert_eq!((stops.n, stops.equal_share), (2, 1.0));
    let text = paired_csv(&["plant.kind".into()], &rows);
    assert!(text.lines().next().unwrap().starts_with("point,plant.kind,approach,metric,n,mean_diff,ci_lo,ci_hi,"));
    assert!(text.contains("\n1,native-rk4,1,t_time_s,2,0.25,"), "{text}");
    assert_eq!(paired_rows(&points[..1], &["1".to_string()]), vec![], "a single point has nothing to pair");
}

/// Demšar (2006, JMLR 7, Sect. 3.2.2 and Table 6): the AUC of C4.5 and three variants on 14
/// data sets. Its published figures: mean ranks 3.143, 2.000, 2.893, 1.964; χ²_F = 9.28;
/// F_F = 3.69; Nemenyi CD = 1.25 at α = 0.05 and 1.12 at α = 0.10, so that at 0.10 C4.5 is
/// worse than C4.5+m and C4.5+m+cf and no other pair differs.
#[test]
fn friedman_and_nemenyi_reproduce_demsars_worked_example() {
    use safezones::metrics::rank::{friedman, nemenyi_critical_difference};
    let auc = [
        [0.763, 0.768, 0.771, 0.798],
        [0.599, 0.591, 0.590, 0.569],
        [0.954, 0.971, 0.968, 0.967],
        [0.628, 0.661, 0.654, 0.654],
        [0.882, 0.888, 0.886, 0.898],
        [0.936, 0.931, 0.916, 0.931],
        [0.661, 0.668, 0.609, 0.685],
        [0.583, 0.583, 0.563, 0.625],
        [0.775, 0.838, 0.866, 0.875],
        [1.000, 1.000, 1.000, 1.000],
        [0.940, 0.962, 0.965, 0.962],
        [0.619, 0.666, 0.614, 0.669],
        [0.972, 0.981, 0.975, 0.975],
        [0.957, 0.978, 0.946, 0.970],
    ];
    let blocks: Vec<Vec<f64>> = auc.iter().map(|r| r.to_vec()).collect();
    let f = friedman(&blocks, false).unwrap();
    let round = |x: f64, d: i32| (x * 10f64.powi(d)).round() / 10f64.powi(d);
    let ranks: Vec<f64> = f.mean_ranks.iter().map(|r| round(*r, 3)).collect();
    assert_eq!(ranks, [3.143, 2.000, 2.893, 1.964]);
    assert_eq!((f.k, f.n), (4, 14));
    assert_eq!(round(f.chi2, 2), 9.28);
    assert_eq!(round(f.iman_davenport_f, 2), 3.69);
    // χ²(3) beyond 9.28: between its 2.5 % (9.348) and 5 % (7.815) quantiles.
    assert!(f.p_value > 0.025 && f.p_value < 0.05, "{}", f.p_value);
    let (cd05, cd10) =
        (nemenyi_critical_difference(4, 14, 0.05).unwrap(), nemenyi_critical_difference(4, 14, 0.10).unwrap());
    assert_eq!((round(cd05, 2), round(cd10, 2)), (1.25, 1.12));
    let r = &f.mean_ranks;
    let differ: Vec<(usize, usize)> =
        (0..4).flat_map(|i| (i + 1..4).map(move |j| (i, j))).filter(|&(i, j)| (r[i] - r[j]).abs() >= cd10).collect();
    assert_eq!(differ, [(0, 1), (0, 3)], "at 0.10: C4.5 against C4.5+m and C4.5+m+cf");
    assert!(nemenyi_critical_difference(11, 14, 0.05).is_none() && nemenyi_critical_difference(4, 14, 0.01).is_none());
}

/// Ties share the mean of the ranks they span; identical blocks give χ²_F = 0 and p = 1.
#[test]
fn ties_get_average_ranks() {
    use safezones::metrics::rank::{friedman, ranks_with_ties};
    assert_eq!(ranks_with_ties(&[0.5, 0.7, 0.7, 0.9], false).unwrap(), [4.0, 2.5, 2.5, 1.0]);
    assert_eq!(ranks_with_ties(&[0.5, 0.7, 0.7, 0.9], true).unwrap(), [1.0, 2.5, 2.5, 4.0]);
    assert_eq!(ranks_with_ties(&[3.0, 3.0, 3.0], true).unwrap(), [2.0, 2.0, 2.0]);
    assert_eq!(ranks_with_ties(&[2.0, 1.0, 2.0, 1.0, 2.0], true).unwrap(), [4.0, 1.5, 4.0, 1.5, 4.0]);
    assert!(ranks_with_ties(&[1.0, f64::NAN], true).is_none());
    let same = vec![vec![1.0, 2.0, 2.0]; 5];
    let f = friedman(&same, true).unwrap();
    assert_eq!(f.mean_ranks, [1.0, 2.5, 2.5]);
    let all_tied = vec![vec![1.0, 1.0, 1.0]; 5];
    let f = friedman(&all_tied, true).unwrap();
    assert_eq!((f.chi2, f.p_value), (0.0, 1.0));
    assert!(friedman(&[vec![1.0, 2.0]], true).is_none(), "one block");
    assert!(friedman(&[vec![1.0, 2.0], vec![1.0]], true).is_none(), "unequal blocks");
}

/// χ² survival against its closed forms for even degrees of freedom,
/// e^{−x/2} Σ_{i < df/2} (x/2)^i / i!, on both sides of the series/continued-fraction split.
#[test]
fn chi2_survival_matches_its_closed_forms() {
    use safezones::metrics::rank::chi2_survival;
    for df in [2usize, 4, 6, 10] {
        for x in [0.01, 0.5, 1.0, 3.0, 5.9, 6.1, 9.28, 20.0, 60.0] {
            let h = x / 2.0;
            let (mut term, mut sum) = (1.0, 0.0);
            for i in 0..df / 2 {
                if i > 0 {
                    term *= h / i as f64;
                }
                sum += term;
            }
            let exact = (-h).exp() * sum;
            let got = chi2_survival(x, df as f64);
            assert!((got - exact).abs() <= 1e-12 + 1e-10 * exact, "df {df}, x {x}: {got} vs {exact}");
        }
    }
    assert_eq!(chi2_survival(0.0, 3.0), 1.0);
}

/// The leaderboard ranks by T-TIME within each (scenario, task) block every approach finished,
/// leaves the others out, and lists an approach with a contact while moving within v_h after the
/// safe ones however well it ranks; a contact beyond v_h (outside the contract) is listed, and
/// gates nothing.
#[test]
fn the_leaderboard_ranks_finished_blocks_and_gates_on_safety() {
    use safezones::metrics::fluency::ContactClass;
    use safezones::report::leaderboard::{leaderboard_markdown, ranking, Scenario};
    // A clearance ≤ 0 is a contact with the human's contact point within v_h.
    let with_clearance = |mut r: RunRow, c: f64| {
        r.set(Metric::MinSepMoving, Some(c));
        if c <= 0.0 {
            r.set(Metric::ContactDepth(ContactClass::WithinVh), Some(c));
            r.set(Metric::ContactSpeed, Some(1.2));
        }
        r
    };
    // "fast" is quickest on every block but touches the human once; "b" beats "c" on 3 of 4.
    let a: Vec<RunRow> = (0..3)
        .flat_map(|sim| {
            [
                with_clearance(row(sim, "fast", "ok", Some(10.0), 0.0), if sim == 1 { -0.01 } else { 0.1 }),
                with_clearance(row(sim, "b", "ok", Some(11.0 + sim as f64 * 0.1), 0.0), 0.2),
                with_clearance(row(sim, "c", "ok", Some(if sim == 0 { 10.5 } else { 12.0 }), 0.0), 0.3),
            ]
        })
        .collect();
    let b: Vec<RunRow> = vec![
        with_clearance(row(0, "fast", "ok", Some(9.0), 0.0), 0.1),
        with_clearance(row(0, "b", "ok", Some(9.5), 0.0), 0.2),
        with_clearance(row(0, "c", "ok", Some(9.9), 0.0), 0.3),
        with_clearance(row(1, "fast", "ok", Some(9.0), 0.0), 0.1),
        with_clearance(row(1, "b", "timeout", None, 0.0), 0.2),
        with_clearance(row(1, "c", "ok", Some(9.9), 0.0), 0.3),
    ];
    let scenarios = [Scenario { label: "A".into(), rows: &a }, Scenario { label: "B".into(), rows: &b }];
    let order: Vec<String> = ["fast", "b", "c"].map(String::from).to_vec();
    let r = ranking(&scenarios, &order, Gate::Ssm);
    assert_eq!((r.blocks, r.blocks_left_out), (4, 1), "B's sim 1 has a timeout of b");
    let places: Vec<(&str, f64, bool)> =
        r.standings.iter().map(|s| (s.approach.as_str(), s.mean_rank, s.safe)).collect();
    // Blocks: A0 fast 1, c 2, b 3; A1, A2, B0 fast 1, b 2, c 3. Mean ranks: fast 1, b 2.25, c 2.75.
    assert_eq!(places, [("b", 2.25, true), ("c", 2.75, true), ("fast", 1.0, false)]);
    assert_eq!(r.standings[0].timeouts, 1);
    let f = r.friedman.as_ref().unwrap();
    assert_eq!((f.k, f.n), (3, 4));
    let md = leaderboard_markdown("test", &r, &scenarios, &order, Gate::Ssm);
    assert!(md.contains("| 3 | fast (optimal) | 1.000 | -0.0100 | 1 | 0 | 0 | 0 | 0 | 0 | 0 | 0 | ✗ |"), "{md}");

    // The same contact with the human's hand moving faster than v_h: outside the contract, so
    // `fast` passes the gate and leads, its contact listed.
    let beyond: Vec<RunRow> = a
        .iter()
        .cloned()
        .map(|mut r| {
            if let Some(d) = r.get(Metric::ContactDepth(ContactClass::WithinVh)) {
                r.set(Metric::ContactDepth(ContactClass::WithinVh), None);
                r.set(Metric::ContactDepth(ContactClass::BeyondVh), Some(d));
                r.set(Metric::ContactSpeed, Some(2.2));
            }
            r
        })
        .collect();
    let scenarios_beyond = [Scenario { label: "A".into(), rows: &beyond }, Scenario { label: "B".into(), rows: &b }];
    let r = ranking(&scenarios_beyond, &order, Gate::Ssm);
    assert_eq!(r.standings[0].approach, "fast");
    assert!(r.standings.iter().all(|s| s.safe));
    let md = leaderboard_markdown("test", &r, &scenarios_beyond, &order, Gate::Ssm);
    assert!(md.contains("| 1 | fast (optimal) | 1.000 | -0.0100 | 0 | 1 | 0 | 0 | 0 | 0 | 0 | 0 | ✓ |"), "{md}");

    // The contact seen farther off than ξ covers (the sensing's contract broken) and one with the
    // robot standing gate nothing either, and each is counted in its own column.
    for (class, column) in [(ContactClass::Sensing, 2), (ContactClass::Standing, 3)] {
        let moved: Vec<RunRow> = beyond
            .iter()
            .cloned()
            .map(|mut r| {
                if let Some(d) = r.get(Metric::ContactDepth(ContactClass::BeyondVh)) {
                    r.set(Metric::ContactDepth(ContactClass::BeyondVh), None);
                    r.set(Metric::ContactDepth(class), Some(d));
                }
                r
            })
            .collect();
        let sc = [Scenario { label: "A".into(), rows: &moved }, Scenario { label: "B".into(), rows: &b }];
        let r = ranking(&sc, &order, Gate::Ssm);
        assert!(r.standings.iter().all(|s| s.safe), "{class:?}");
        let fast = r.standings.iter().find(|s| s.approach == "fast").unwrap();
        let mut expected = [0; 4];
        expected[column] = 1;
        assert_eq!(fast.contacts, expected, "{class:?}");
    }

    // Judged by harm: under the PFL gate the contact within v_h fails nothing if it stayed
    // within its limit, and a contact above its limit (here b's, in a run without a contact
    // while moving) fails its approach; a run without the figure cannot pass it.
    let judged = |rows: &[RunRow], over_b: f64| -> Vec<RunRow> {
        rows.iter()
            .cloned()
            .map(|mut r| {
                r.set(Metric::PflOverLimit, Some(if r.approach == "b" && r.sim == 0 { over_b } else { 0.0 }));
                r
            })
            .collect()
    };
    for (over_b, safe) in [(0.0, [true, true, true]), (1.0, [true, false, true])] {
        let (ja, jb) = (judged(&a, over_b), judged(&b, 0.0));
        let sc = [Scenario { label: "A".into(), rows: &ja }, Scenario { label: "B".into(), rows: &jb }];
        let r = ranking(&sc, &order, Gate::Pfl);
        let got: Vec<bool> =
            order.iter().map(|a| r.standings.iter().find(|s| &s.approach == a).unwrap().safe).collect();
        assert_eq!(got, safe, "b over its limit {over_b}");
        // Under both rules, fast's contact within v_h fails it again.
        let r = ranking(&sc, &order, Gate::Both);
        assert!(!r.standings.iter().find(|s| s.approach == "fast").unwrap().safe);
    }
    let mut unjudged = judged(&a, 0.0);
    unjudged[0].set(Metric::PflOverLimit, None);
    let sc = [Scenario { label: "A".into(), rows: &unjudged }];
    let r = ranking(&sc, &order, Gate::Pfl);
    let who = &unjudged[0].approach;
    assert!(!r.standings.iter().find(|s| &s.approach == who).unwrap().safe, "unjudged");

    // A run the robot's safety layer faulted leaves its block out and gates its approach, whose
    // clearance is positive everywhere.
    let mut faulted = a.clone();
    let k = faulted.iter().position(|r| r.sim == 2 && r.approach == "c").unwrap();
    faulted[k] = with_clearance(row(2, "c", "fault", None, 0.0), 0.3);
    let scenarios = [Scenario { label: "A".into(), rows: &faulted }];
    let r = ranking(&scenarios, &order, Gate::Ssm);
    assert_eq!((r.blocks, r.blocks_left_out), (2, 1));
    let c = r.standings.iter().find(|s| s.approach == "c").unwrap();
    assert_eq!((c.faults, c.safe), (1, false));
    assert!(r.standings.iter().find(|s| s.approach == "b").unwrap().safe);
    let md = leaderboard_markdown("test", &r, &scenarios, &order, Gate::Ssm);
    assert!(md.contains("| c | 2 / 3 | 1 | "), "the scenario's row counts the fault: {md}");
}

/// A block in which some approach did not finish is ranked, not dropped: the finished runs by
/// T-TIME, then the unfinished ones by the share of the task done (`progress_pct`, higher
/// first); a run without the value (a file of an earlier version) still leaves its block out.
#[test]
fn the_leaderboard_ranks_unfinished_runs_by_progress_after_finished_ones() {
    use safezones::report::leaderboard::{leaderboard_markdown, ranking, Scenario};
    let with_progress = |mut r: RunRow, p: Option<f64>| {
        r.set(Metric::ProgressPct, p);
        r
    };
    let rows: Vec<RunRow> = vec![
        // Block 0: a finishes slowest, b and c do not; b got further than c.
        with_progress(row(0, "a", "ok", Some(50.0), 0.0), Some(100.0)),
        with_progress(row(0, "b", "timeout", None, 0.0), Some(80.0)),
        with_progress(row(0, "c", "timeout", None, 0.0), Some(20.0)),
        // Block 1: nobody finishes; c got furthest, then a, then b.
        with_progress(row(1, "a", "timeout", None, 0.0), Some(40.0)),
        with_progress(row(1, "b", "timeout", None, 0.0), Some(10.0)),
        with_progress(row(1, "c", "timeout", None, 0.0), Some(90.0)),
        // Block 2: all finish, c fastest.
        with_progress(row(2, "a", "ok", Some(12.0), 0.0), Some(100.0)),
        with_progress(row(2, "b", "ok", Some(13.0), 0.0), Some(100.0)),
        with_progress(row(2, "c", "ok", Some(11.0), 0.0), Some(100.0)),
        // Block 3: b's run has no progress_pct: left out.
        with_progress(row(3, "a", "ok", Some(12.0), 0.0), Some(100.0)),
        with_progress(row(3, "b", "timeout", None, 0.0), None),
        with_progress(row(3, "c", "ok", Some(11.0), 0.0), Some(100.0)),
    ];
    let scenarios = [Scenario { label: "S".into(), rows: &rows }];
    let order: Vec<String> = ["a", "b", "c"].map(String::from).to_vec();
    let r = ranking(&scenarios, &order, Gate::Ssm);
    assert_eq!((r.blocks, r.blocks_unfinished, r.blocks_left_out), (3, 2, 1));
    // Ranks: block 0 a 1, b 2, c 3; block 1 c 1, a 2, b 3; block 2 c 1, a 2, b 3.
    let f = r.friedman.as_ref().unwrap();
    assert_eq!(f.mean_ranks, vec![5.0 / 3.0, 8.0 / 3.0, 5.0 / 3.0]);
    let md = leaderboard_markdown("test", &r, &scenarios, &order, Gate::Ssm);
    assert!(md.contains("3 blocks, 2 of them with an unfinished run (1 left out"), "{md}");
}

/// The critical-difference diagram's groups: maximal runs of sorted mean ranks within CD of
/// their first, none inside another (Demšar's example at α = 0.10, CD 1.12: C4.5+m+cf, C4.5+m
/// and C4.5+cf form one group, C4.5+cf and C4.5 another).
#[test]
fn cd_groups_are_the_maximal_runs_within_the_critical_difference() {
    use safezones::report::cd_plot::cd_groups;
    assert_eq!(cd_groups(&[1.964, 2.000, 2.893, 3.143], 1.12), [(0, 2), (2, 3)]);
    assert_eq!(cd_groups(&[1.0, 2.0, 3.0], 0.5), []);
    assert_eq!(cd_groups(&[1.0, 1.1, 1.2, 1.3], 0.5), [(0, 3)]);
}

/// A leaderboard's title fits its diagram: at 18 px the committed leaderboard's ran past the
/// 1000 px image (its right end, "α = 0.05 (Friedman χ² = …)", cut off), so the title shrinks to
/// the largest size that fits within the margins; a short title keeps 18 px.
#[test]
fn a_critical_difference_diagrams_title_fits_its_image() {
    use safezones::report::cd_plot::{fitted_title_size, title_width};
    let long = "leaderboard: mean rank over 1300 (scenario, task) blocks (finished by T-TIME, then unfinished by \
                progress); Nemenyi CD at α = 0.05 (Friedman χ² = 8903.3)";
    let max = 1000 - 24;
    assert!(title_width(long, 18) > max, "the long title fits at 18 px: {} px", title_width(long, 18));
    let size = fitted_title_size(long, max);
    assert!((10..18).contains(&size), "size {size}");
    assert!(title_width(long, size) <= max && title_width(long, size + 1) > max);
    assert_eq!(fitted_title_size("recorded: leaderboard", max), 18);
}

/// A sweep figure's title and point labels fit their space: the stage-5 sweep's title (eight
/// swept keys) ran past the 1500 px image at 19 px, and the robots sweep's "kinova-j2s6s200"
/// ran into its neighbours' labels. The title shrinks; a label is cut, ending in "…".
#[test]
fn a_sweep_figures_title_and_labels_fit_their_space() {
    use safezones::report::cd_plot::{fitted_label, fitted_size, title_width};
    let long = "Sweep over human.pose / human.motion.heading_offset_rad / human.motion.lateral_offset_m / \
                human.motion.offset_m[0] / human.motion.start_time_s / human.motion.turn / supervisor.restart / \
                supervisor.restart_dwell_s: mean per point with its 95 % bootstrap band; (1) blue, (3) orange";
    let max = 1500 - 24;
    assert!(title_width(long, 19) > max);
    let size = fitted_size(long, max, 19);
    assert!(title_width(long, size) <= max && (size == 10 || title_width(long, size + 1) > max), "size {size}");
    assert_eq!(fitted_size("Sweep over experiment.human", max, 19), 19);

    let share = 55;
    assert!(title_width("kinova-j2s6s200", 14) > share);
    let cut = fitted_label("kinova-j2s6s200", share, 14);
    assert!(cut.ends_with('…') && cut.len() > "…".len(), "{cut}");
    assert!(title_width(&cut, 14) <= share, "{cut}");
    assert!("kinova-j2s6s200".starts_with(cut.trim_end_matches('…')));
    assert_eq!(fitted_label("panda", share, 14), "panda");
    assert_eq!(fitted_label("kinova-j2s6s200", 1, 14), "…");
}
