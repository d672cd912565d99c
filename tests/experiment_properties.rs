//! A property of every experiment file: random mutations of `experiments/smoke.toml` (numbers to
//! 0, −1, NaN, ±inf or 1e300; arrays emptied or shortened; strings to an unknown word; keys
//! dropped; one to three at a time) are either refused with an error that names a key (or the
//! line of one), or run — native-euler, one simulation, a 2 s timeout — to a status with every
//! metric finite or empty and a cause for every divergence. 2,000 cases, from a fixed seed,
//! evaluated on all cores; a failure prints the mutated file.
mod common;

use rayon::prelude::*;
use safezones::error::Error;
use safezones::experiment::{run_one, Experiment};
use safezones::sim::RunStatus;

/// One step into a TOML document.
#[derive(Debug, Clone, PartialEq)]
enum Step {
    Key(String),
    Index(usize),
}

/// What is done at a place in the document.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Mutation {
    Number(f64),
    Empty,
    Shorten,
    Unknown,
    Drop,
}

const NUMBERS: [f64; 6] = [0.0, -1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300];

/// Every (place, mutation) that applies to `v` at `path`.
fn candidates(v: &toml::Value, path: &mut Vec<Step>, out: &mut Vec<(Vec<Step>, Mutation)>) {
    match v {
        toml::Value::Integer(_) | toml::Value::Float(_) => {
            out.extend(NUMBERS.iter().map(|&n| (path.clone(), Mutation::Number(n))));
        }
        toml::Value::String(_) => out.push((path.clone(), Mutation::Unknown)),
        toml::Value::Array(a) => {
            out.push((path.clone(), Mutation::Empty));
            if a.len() > 1 {
                out.push((path.clone(), Mutation::Shorten));
            }
            for (i, x) in a.iter().enumerate() {
                path.push(Step::Index(i));
                candidates(x, path, out);
                path.pop();
            }
        }
        toml::Value::Table(t) => {
            for (k, x) in t {
                path.push(Step::Key(k.clone()));
                out.push((path.clone(), Mutation::Drop));
                candidates(x, path, out);
                path.pop();
            }
        }
        _ => {}
    }
}

/// Applies `m` at `path` (a no-op when an earlier mutation removed the place).
fn apply(doc: &mut toml::Value, path: &[Step], m: Mutation) {
    let (last, parent) = path.split_last().expect("a mutation has a place");
    let mut here = doc;
    for s in parent {
        let next = match (s, here) {
            (Step::Key(k), toml::Value::Table(t)) => t.get_mut(k),
            (Step::Index(i), toml::Value::Array(a)) => a.get_mut(*i),
            _ => None,
        };
        let Some(next) = next else { return };
        here = next;
    }
    match (last, here) {
        (Step::Key(k), toml::Value::Table(t)) if m == Mutation::Drop => {
            t.remove(k);
        }
        (Step::Key(k), toml::Value::Table(t)) => {
            if let Some(v) = t.get_mut(k) {
                mutate_value(v, m);
            }
        }
        (Step::Index(i), toml::Value::Array(a)) if m == Mutation::Drop => {
            if *i < a.len() {
                a.remove(*i);
            }
        }
        (Step::Index(i), toml::Value::Array(a)) => {
            if let Some(v) = a.get_mut(*i) {
                mutate_value(v, m);
            }
        }
        _ => {}
    }
}

fn mutate_value(v: &mut toml::Value, m: Mutation) {
    match m {
        Mutation::Number(n) if n.fract() == 0.0 && n.abs() < 1e18 && v.is_integer() => {
            *v = toml::Value::Integer(n as i64)
        }
        Mutation::Number(n) => *v = toml::Value::Float(n),
        Mutation::Empty => *v = toml::Value::Array(Vec::new()),
        Mutation::Shorten => {
            if let toml::Value::Array(a) = v {
                a.pop();
            }
        }
        Mutation::Unknown => *v = toml::Value::String("no-such-thing".into()),
        Mutation::Drop => {}
    }
}

/// Whether a refusal names what it refuses: a key (`key \`…\``, `field \`…\``) or the line of
/// the file where the parser stopped.
fn names_a_key(e: &Error) -> bool {
    match e {
        Error::Invalid { key, .. } => !key.is_empty(),
        Error::Parse { message, .. } => message.contains("line ") || message.contains("field `"),
        Error::Io { .. } | Error::Interrupted { .. } => false,
    }
}

#[test]
fn mutated_experiment_files_are_refused_by_key_or_run_to_a_finite_status() {
    let base_text = common::smoke_text().replace("kind = \"rapier\"", "kind = \"native-euler\"");
    assert!(base_text.contains("kind = \"native-euler\""));
    let base: toml::Value = toml::from_str(&base_text).unwrap();
    let mut places = Vec::new();
    candidates(&base, &mut Vec::new(), &mut places);
    assert!(places.len() > 300, "{} places", places.len());
    let dir = common::temp_dir("experiment-properties");
    let mut rng = common::Rng(2026);
    let cases: Vec<Vec<usize>> = (0..2000)
        .map(|_| {
            let k = 1 + (rng.next_u64() % 3) as usize;
            (0..k).map(|_| (rng.next_u64() % places.len() as u64) as usize).collect()
        })
        .collect();
    let outcomes: Vec<(bool, usize)> = cases
        .par_iter()
        .enumerate()
        .map(|(c, picks)| {
            let mut doc = base.clone();
            for &p in picks {
                apply(&mut doc, &places[p].0, places[p].1);
            }
            let text = toml::to_string(&doc).unwrap();
            let file = dir.join(format!("case-{c}.toml"));
            std::fs::write(&file, &text).unwrap();
            let shown = || format!("case {c}: {:?}\n{text}", picks.iter().map(|&p| &places[p]).collect::<Vec<_>>());
            let loaded = std::panic::catch_unwind(|| Experiment::load(&file))
                .unwrap_or_else(|_| panic!("the loader panicked on {}", shown()));
            let plan = match loaded {
                Err(e) => {
                    assert!(names_a_key(&e), "refused without naming a key: {e}\n{}", shown());
                    let _ = std::fs::remove_file(&file);
                    return (false, 0);
                }
                Ok(Experiment::Sweep(_)) => panic!("a mutation made a sweep: {}", shown()),
                Ok(Experiment::Single(mut plan)) => {
                    plan.spec.experiment.timeout_s = plan.spec.experiment.timeout_s.min(2.0);
                    plan
                }
            };
            let mut runs = 0;
            for a in 0..plan.approaches.len() {
                // A task the generator cannot make is refused when the run asks for it, by key.
                let one = match run_one(&plan, 0, a) {
                    Ok(one) => one,
                    Err(e) => {
                        assert!(names_a_key(&e), "run refused without naming a key: {e}\n{}", shown());
                        break;
                    }
                };
                let r = &one.row;
                assert!(r.values.iter().flatten().all(|v| v.is_finite()), "a metric not finite: {r:?}\n{}", shown());
                assert_eq!(r.status == RunStatus::Diverged, r.diverged_cause.is_some(), "{r:?}");
                runs += 1;
            }
            let _ = std::fs::remove_file(&file);
            (true, runs)
        })
        .collect();
    let ran = outcomes.iter().filter(|o| o.0).count();
    println!(
        "{} cases: {ran} ran ({} runs), {} refused",
        outcomes.len(),
        outcomes.iter().map(|o| o.1).sum::<usize>(),
        outcomes.len() - ran
    );
    assert!(ran > 200 && ran < 1900, "the mutations both pass and fail validation: {ran} ran");
}
