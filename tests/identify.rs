//! The committed identification (`results/identify/`, README "What was identified, from what")
//! read back: its J is the objective of `experiments/identify.toml` recomputed from the points'
//! runs, the chosen point is its minimum, and humans/operator-p95-carrying.toml (the default
//! before the staged identification, tests/identify_staged.rs) carries the chosen values.
mod common;

use common::read_rel as read;

/// Rows of a CSV file without its `#` comment lines, as maps from the header.
fn csv_rows(text: &str) -> Vec<std::collections::HashMap<String, String>> {
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines.map(|l| header.iter().cloned().zip(l.split(',').map(String::from)).collect()).collect()
}

fn num(s: &str) -> f64 {
    s.parse().unwrap_or_else(|_| panic!("not a number: {s:?}"))
}

#[test]
fn the_chosen_point_is_the_objectives_minimum_and_the_carrying_human_carries_it() {
    let protocol: toml::Table = read("experiments/identify.toml").parse().unwrap();
    let objective = &protocol["sweep"]["objective"];
    let approach = objective["approach"].as_str().unwrap();
    let keys: Vec<String> =
        protocol["sweep"]["axis"].as_array().unwrap().iter().map(|a| a["key"].as_str().unwrap().to_string()).collect();
    let rows = csv_rows(&read("results/identify/objective.csv"));
    let n_points = 3 * 3 * 20;
    assert_eq!(rows.len(), n_points, "one row per point of the protocol");
    let sweep: Vec<_> =
        csv_rows(&read("results/identify/sweep.csv")).into_iter().filter(|r| r["approach"] == approach).collect();
    let mut best: Option<(f64, usize)> = None;
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(num(&r["point"]) as usize, k);
        // J recomputed from the point's own runs.
        let runs: Vec<_> = csv_rows(&read(&format!("results/identify/points/{k}/runs.csv")))
            .into_iter()
            .filter(|r| r["approach"] == approach)
            .collect();
        assert_eq!(runs.len(), 100, "point {k}: Table 2's 100 tasks");
        // A faulted run counts in no term; a timeout leaves the point without J.
        let finished = runs.iter().all(|r| r["status"] == "ok" || r["status"] == "fault");
        let runs: Vec<_> = runs.into_iter().filter(|r| r["status"] != "fault").collect();
        let mean = |metric: &str| runs.iter().map(|r| num(&r[metric])).sum::<f64>() / runs.len() as f64;
        let mut j = 0.0;
        for t in objective["mean"].as_array().unwrap() {
            let metric = t["metric"].as_str().unwrap();
            let m = if finished { mean(metric) } else { f64::NAN };
            if finished {
                // The same mean as sweep.csv's.
                let s = sweep.iter().find(|s| num(&s["point"]) as usize == k).unwrap();
                assert!((num(&s[&format!("{metric}_mean")]) - m).abs() < 1e-9, "point {k}: {metric}");
            }
            j += ((m - t["target"].as_float().unwrap()) / t["scale"].as_float().unwrap()).powi(2);
        }
        for t in objective["share_not"].as_array().unwrap() {
            let (metric, value) = (t["metric"].as_str().unwrap(), t["value"].as_integer().unwrap() as f64);
            let off = runs.iter().filter(|r| r["status"] != "ok" || num(&r[metric]) != value).count();
            let share = off as f64 / runs.len() as f64;
            assert_eq!(num(&r[&format!("{metric}_share_not_{value}")]), share, "point {k}");
            j += (share / t["scale"].as_float().unwrap()).powi(2);
        }
        if finished {
            assert!((num(&r["j"]) - j).abs() <= 1e-9 * j.max(1.0), "point {k}: J {} vs {j}", r["j"]);
            if best.is_none_or(|(b, _)| j < b) {
                best = Some((j, k));
            }
        } else {
            assert_eq!(r["j"], "", "point {k}: a run did not finish, so no J");
        }
    }
    let (_, chosen) = best.expect("some point has every run finished");
    let flagged: Vec<usize> = rows.iter().enumerate().filter(|(_, r)| r["chosen"] == "true").map(|(k, _)| k).collect();
    assert_eq!(flagged, vec![chosen], "objective.csv flags the minimum");

    // The carrying human (Table 2's default until the staged identification) carries them.
    let human: toml::Table = read("humans/operator-p95-carrying.toml").parse().unwrap();
    let value_of = |key: &str| -> toml::Value {
        let mut v = toml::Value::Table(human.clone());
        for part in key.trim_start_matches("human.").split('.') {
            v = match part.split_once('[') {
                Some((name, index)) => v[name][index.trim_end_matches(']').parse::<usize>().unwrap()].clone(),
                None => v[part].clone(),
            };
        }
        v
    };
    for key in &keys {
        let chosen_text = &rows[chosen][key];
        let default = match value_of(key) {
            toml::Value::String(s) => s,
            toml::Value::Float(f) => f.to_string(),
            other => other.to_string(),
        };
        assert_eq!(&default, chosen_text, "humans/operator-p95.toml: {key}");
    }
}
