//! Sweeps: an experiment file with a `[sweep]` table expands into a grid of ordinary plans
//! (points). Each axis names one key — of the experiment itself (`supervisor.*`, `task.*`,
//! `plant.*`, `controller.*`), of an approach's parameters (`approach.<name>.<param>`) or of
//! the referenced human or robot file (`human.*`, `robot.*`) — and a list of values; a point
//! is the base experiment with one value per axis put in place, validated exactly as a file
//! written by hand with those values would be. Every point keeps the experiment's seed and
//! simulations, so all points run the same random tasks (paired across points as well as
//! across approaches). Expansion is pure: parse, check every axis value alone, then every point.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::plan::{referenced_files, Plan, PointRecord, Provenance};
use super::spec::{AxisSpec, ExperimentFile, FromSpec, HumanContract, ObjectiveSpec, SweepSpec, TermRuns};
use super::toml_path::{parse_steps, put, slot, Step};
use crate::error::{Error, Result};
use crate::human::model::spec::HumanFile;
use crate::robot::model::spec::RobotFile;
use crate::safety::strategies::Registry;

/// Most points a sweep may have.
pub const MAX_POINTS: usize = 10_000;

/// Sections of the experiment file a sweep key may point into.
const EXPERIMENT_SECTIONS: [&str; 6] = ["supervisor", "task", "plant", "controller", "metrics", "perception"];

/// Which document an axis edits, and where in it.
#[derive(Debug, Clone)]
enum Target {
    /// The experiment file (approach parameters included, as `approach[i].params.…`).
    Experiment(Vec<Step>),
    /// The human file.
    Human(Vec<Step>),
    /// The robot file.
    Robot(Vec<Step>),
    /// Which human file the experiment names (`experiment.human`): each value a path relative
    /// to the experiment file, as the key itself.
    HumanFile(Vec<Step>),
    /// Which robot file the experiment names (`experiment.robot`), as `HumanFile`.
    RobotFile(Vec<Step>),
}

/// One axis of a sweep.
#[derive(Debug, Clone)]
pub struct Axis {
    /// The key as written.
    pub key: String,
    /// Its values, in order (ranges expanded).
    pub values: Vec<toml::Value>,
    target: Target,
    /// Axes of one group are paired element-wise; groups form their cartesian product.
    group: usize,
    /// Where it was written, for messages (`sweep.axis[2]`, `sweep.from`).
    at: String,
}

/// One grid point: an ordinary plan and the values that made it.
pub struct Point {
    /// Index in the grid (its folder is `points/<index>`).
    pub index: usize,
    /// One value per axis.
    pub values: Vec<toml::Value>,
    /// The validated experiment of this point.
    pub plan: Plan,
}

/// An expanded sweep.
pub struct Sweep {
    /// The sweep file.
    pub file: PathBuf,
    /// The parsed file, `[sweep]` included.
    pub base: ExperimentFile,
    /// The axes, in file order.
    pub axes: Vec<Axis>,
    /// Axes paired element-wise (else their cartesian product).
    pub zip: bool,
    /// How many of the first axes list the points of an earlier sweep (`[sweep.from]`; 0
    /// without it). They are zipped: one value each per listed point.
    pub listed: usize,
    /// The points: the first axis varies slowest.
    pub points: Vec<Point>,
    /// The combinations left out under `[sweep] faster_than_v_h = "skip"`.
    pub skipped: Vec<SkippedPoint>,
    /// `[sweep] lines_over`: the axis key `sweep-slices.png` draws on its x axis.
    pub lines_over: Option<String>,
}

/// The grid as recorded in a sweep's manifest (what `report` and `merge` read back).
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    /// The axes, in order.
    pub axis: Vec<GridAxis>,
    /// Whether the axes were zipped.
    pub zip: bool,
    /// Whether the first axes list points taken from an earlier sweep (no product to draw).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub listed: bool,
    /// Every point's values, one per key.
    pub point: Vec<GridPoint>,
    /// The combinations left out because their human breaks the v_h contract
    /// (`[sweep] faster_than_v_h = "skip"`), in grid order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub skipped: Vec<SkippedPoint>,
    /// `[sweep] lines_over`: the key on the x axis of `sweep-slices.png`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lines_over: Option<String>,
}

/// A combination of a sweep's axes left out of its points: its values and why.
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SkippedPoint {
    /// Its values, one per key.
    pub values: Vec<toml::Value>,
    /// Why it was left out.
    pub reason: String,
}

/// One axis of a [`Grid`].
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GridAxis {
    /// The key.
    pub key: String,
    /// Its values (ranges expanded).
    pub values: Vec<toml::Value>,
}

/// One point of a [`Grid`].
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GridPoint {
    /// Index (folder `points/<index>`).
    pub index: usize,
    /// Its values, one per key.
    pub values: Vec<toml::Value>,
}

/// A sweep's manifest: provenance, the file as run (paths resolved) and the grid.
#[derive(Debug, Serialize)]
struct SweepManifest<'a> {
    provenance: Provenance,
    experiment: &'a ExperimentFile,
    grid: Grid,
}

/// Checks a `[sweep.objective]`: its approach is one of the experiment's, its metrics are
/// columns of `runs.csv`, targets finite, scales finite and > 0, `x` one of the axes' keys.
fn check_objective(
    o: &ObjectiveSpec,
    base: &ExperimentFile,
    axes: &[Axis],
) -> std::result::Result<(), (String, String)> {
    let names: Vec<&str> = base.approach.iter().map(|a| a.name.as_str()).collect();
    if !names.contains(&o.approach.as_str()) {
        return Err((
            "approach".into(),
            format!("is `{}`; allowed: an approach of the experiment ({})", o.approach, names.join(", ")),
        ));
    }
    let keys: Vec<&str> = axes.iter().map(|a| a.key.as_str()).collect();
    if !keys.contains(&o.x.as_str()) {
        return Err(("x".into(), format!("is `{}`; allowed: the key of an axis ({})", o.x, keys.join(", "))));
    }
    if let Some(per) = o.per.as_deref().filter(|p| !keys.contains(p)) {
        return Err(("per".into(), format!("is `{per}`; allowed: the key of an axis ({})", keys.join(", "))));
    }
    if o.mean.is_empty() && o.share_not.is_empty() && o.share.is_empty() {
        return Err(("mean".into(), "share_not and share are all empty; allowed: at least one term".into()));
    }
    let sims = base.experiment.simulations;
    // One term at `at` (e.g. mean[0]): its runs, its metric, its numbers that must be finite
    // (target, value) by key, its scale.
    let term = |at: String, runs: TermRuns, numbers: &[(&str, f64)], scale: f64| {
        if let Some(a) = runs.approach.filter(|a| !names.contains(a)) {
            return Err((
                format!("{at}.approach"),
                format!("is `{a}`; allowed: an approach of the experiment ({})", names.join(", ")),
            ));
        }
        if let Some([a, b]) = runs.sims.filter(|[a, b]| a > b || *b >= sims) {
            return Err((
                format!("{at}.sims"),
                format!("is [{a}, {b}]; allowed: [first, last] with first <= last < experiment.simulations = {sims}"),
            ));
        }
        if let Some((what, x)) = numbers.iter().find(|(_, x)| !x.is_finite()) {
            return Err((format!("{at}.{what}"), format!("is {x}; allowed: a finite number")));
        }
        if !(scale.is_finite() && scale > 0.0) {
            return Err((format!("{at}.scale"), format!("is {scale}; allowed: a finite number > 0")));
        }
        Ok(())
    };
    for (i, t) in o.mean.iter().enumerate() {
        term(format!("mean[{i}]"), t.runs(), &[("target", t.target)], t.scale)?;
    }
    for (i, t) in o.share_not.iter().enumerate() {
        term(format!("share_not[{i}]"), t.runs(), &[("value", t.value)], t.scale)?;
    }
    for (i, t) in o.share.iter().enumerate() {
        term(format!("share[{i}]"), t.runs(), &[("value", t.value), ("target", t.target)], t.scale)?;
    }
    Ok(())
}

/// Renders a value for messages and file names (`0.005`, `"rapier"`, `[1, 2]`).
pub fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => format!("{s:?}"),
        other => other.to_string(),
    }
}

impl Sweep {
    /// Expands the sweep `sweep` of the experiment `base` (read from `file`) into its points,
    /// their strategies built from `registry`.
    pub(super) fn expand(
        file: &Path,
        mut base: ExperimentFile,
        sweep: &SweepSpec,
        registry: &Registry,
    ) -> Result<Sweep> {
        let bad = |key: String, msg: String| Error::invalid(file, key, msg);
        // The base must be a valid experiment on its own: its errors are reported as they are.
        base.sweep = None;
        let base_plan = Plan::from_spec(file, base.clone(), None, None, registry)?;
        base.sweep = Some(sweep.clone());
        if sweep.axis.is_empty() && sweep.from.is_none() {
            return Err(bad(
                "sweep.axis".into(),
                "is empty; allowed: at least one [[sweep.axis]] with a key, or [sweep.from]".into(),
            ));
        }
        let docs = Documents::new(&base_plan, registry);
        let mut axes = Vec::with_capacity(sweep.axis.len());
        if let Some(from) = &sweep.from {
            let (keys, kept) = points_from(file, from).map_err(|(k, m)| bad(format!("sweep.from.{k}"), m))?;
            for (k, key) in keys.iter().enumerate() {
                let target = resolve_key(&base_plan, key).map_err(|m| bad("sweep.from.folder".into(), m))?;
                docs.check_key(&target).map_err(|m| bad("sweep.from.folder".into(), format!("`{key}`: {m}")))?;
                let mut values = Vec::with_capacity(kept.len());
                for p in &kept {
                    let v = docs
                        .check_value(&target, p[k].clone())
                        .map_err(|m| bad("sweep.from.folder".into(), format!("for `{key}`: {m}")))?;
                    values.push(v);
                }
                axes.push(Axis { key: key.clone(), values, target, group: 0, at: "sweep.from".into() });
            }
        }
        let n_listed = axes.len();
        for (i, a) in sweep.axis.iter().enumerate() {
            let at = format!("sweep.axis[{i}]");
            if axes.iter().any(|b| b.key == a.key) {
                return Err(bad(format!("{at}.key"), format!("`{}` has two axes; allowed: one axis per key", a.key)));
            }
            let target = resolve_key(&base_plan, &a.key).map_err(|m| bad(format!("{at}.key"), m))?;
            docs.check_key(&target).map_err(|m| {
                bad(
                    format!("{at}.key"),
                    format!("`{}` is not a key of its file: {m}; {}", a.key, where_keys_may_point()),
                )
            })?;
            let values = axis_values(a).map_err(|(k, m)| bad(format!("{at}.{k}"), m))?;
            let mut checked = Vec::with_capacity(values.len());
            for (j, v) in values.into_iter().enumerate() {
                let v = docs
                    .check_value(&target, v)
                    .map_err(|m| bad(format!("{at}.values[{j}]"), format!("for `{}`: {m}", a.key)))?;
                checked.push(v);
            }
            // The listed points are group 0; own axes follow, zipped into one group or each its own.
            let group = (n_listed > 0) as usize + if sweep.zip { 0 } else { i };
            axes.push(Axis { key: a.key.clone(), values: checked, target, group, at });
        }
        if let Some(o) = &sweep.objective {
            check_objective(o, &base, &axes).map_err(|(k, m)| bad(format!("sweep.objective.{k}"), m))?;
        }
        if let Some(x) = &sweep.lines_over {
            let own: Vec<&str> = axes[n_listed..].iter().map(|a| a.key.as_str()).collect();
            if sweep.zip || n_listed > 0 || own.len() < 2 || !own.contains(&x.as_str()) {
                return Err(bad(
                    "sweep.lines_over".into(),
                    format!(
                        "is `{x}`; allowed: the key of one of two or more crossed axes (not zipped, not \
                         [sweep.from]): {}",
                        if own.is_empty() { "this sweep has none".into() } else { own.join(", ") }
                    ),
                ));
            }
        }
        let combos = grid_indices(&axes).map_err(|(k, m)| bad(k, m))?;
        let mut points = Vec::with_capacity(combos.len());
        let mut skipped = Vec::new();
        let skip = sweep.faster_than_v_h == HumanContract::Skip;
        for combo in combos {
            let index = points.len();
            let values: Vec<toml::Value> = combo.iter().zip(&axes).map(|(&j, a)| a.values[j].clone()).collect();
            let described = describe(&axes, &values);
            let invalid = |e: Error| {
                Error::invalid(file, "sweep", format!("point {index} ({described}) is not a valid experiment: {e}"))
            };
            // The v_h contract: a human outside it (or whose `within-speed` turn cannot keep
            // within it) is refused, or, under `faster_than_v_h = "skip"`, left out.
            let plan = match docs.point_plan(file, &axes, &values) {
                Err(e) if skip && breaks_speed_contract(&e) => {
                    skipped.push(SkippedPoint { values, reason: e.to_string() });
                    continue;
                }
                other => other.map_err(invalid)?,
            };
            if let Err(e) = plan.check_human_contract() {
                if !skip {
                    return Err(invalid(e));
                }
                skipped.push(SkippedPoint { values, reason: e.to_string() });
                continue;
            }
            let mut plan = plan;
            plan.point = Some(PointRecord {
                index,
                values: axes.iter().zip(&values).map(|(a, v)| (a.key.clone(), v.clone())).collect(),
            });
            points.push(Point { index, values, plan });
        }
        if points.is_empty() {
            return Err(bad(
                "sweep.faster_than_v_h".into(),
                format!("is \"skip\", and every one of the {} points breaks the v_h contract", skipped.len()),
            ));
        }
        let lines_over = sweep.lines_over.clone();
        Ok(Sweep {
            file: file.to_path_buf(),
            base,
            axes,
            zip: sweep.zip,
            listed: n_listed,
            points,
            skipped,
            lines_over,
        })
    }

    /// The grid as recorded in the manifest.
    pub fn grid(&self) -> Grid {
        Grid {
            axis: self.axes.iter().map(|a| GridAxis { key: a.key.clone(), values: a.values.clone() }).collect(),
            zip: self.zip,
            listed: self.listed > 0,
            point: self.points.iter().map(|p| GridPoint { index: p.index, values: p.values.clone() }).collect(),
            skipped: self.skipped.clone(),
            lines_over: self.lines_over.clone(),
        }
    }

    /// The manifest text (TOML) of the whole sweep.
    pub fn manifest(&self) -> String {
        let mut resolved = self.base.clone();
        let (robot, human) = referenced_files(&self.file, &self.base);
        resolved.experiment.robot = robot.display().to_string();
        resolved.experiment.human = human.display().to_string();
        let m = SweepManifest {
            provenance: Provenance::of(&self.file, self.base.experiment.seed),
            experiment: &resolved,
            grid: self.grid(),
        };
        toml::to_string(&m).expect("the sweep manifest serialises")
    }

    /// What `validate` prints for a sweep: its size and every point's values (CSV after two
    /// `#` lines).
    pub fn describe(&self) -> String {
        let values = |a: &Axis| format!("{} ({} values)", a.key, a.values.len());
        let own: Vec<String> = self.axes[self.listed..].iter().map(values).collect();
        let own = match (own.len(), self.zip) {
            (0, _) => None,
            (1, _) => Some(format!("one axis, {}", own[0])),
            (_, true) => Some(format!("zipped axes {}", own.join(", "))),
            (_, false) => Some(format!("the product of {}", own.join(" × "))),
        };
        let listed = (self.listed > 0).then(|| {
            let from = self.base.sweep.as_ref().and_then(|s| s.from.as_ref()).map_or("", |f| f.folder.as_str());
            format!("{} points listed from {from} ({} keys)", self.axes[0].values.len(), self.listed)
        });
        let shape = match (listed, own) {
            (Some(l), Some(o)) => format!("{l} × {o}"),
            (l, o) => l.or(o).expect("a sweep has axes"),
        };
        let simulated: f64 = self
            .points
            .iter()
            .map(|p| (p.plan.spec.experiment.simulations * p.plan.approaches.len()) as f64 * p.plan.nominal_run_s())
            .sum();
        let first = &self.points[0].plan;
        let mut text = format!(
            "# sweep {}: {} points{}, {shape}\n# {} simulations × {} approaches per point = {} runs, at least {:.0} simulated s \
             (nominal task time; stops lengthen runs)\n",
            self.base.experiment.name,
            self.points.len(),
            if self.skipped.is_empty() {
                String::new()
            } else {
                format!(" ({} more left out by the v_h contract)", self.skipped.len())
            },
            first.spec.experiment.simulations,
            first.approaches.len(),
            self.runs(),
            simulated
        );
        let keys: Vec<String> =
            self.axes.iter().map(|a| crate::report::sweep::csv_cell(&toml::Value::String(a.key.clone()))).collect();
        text.push_str(&format!("point,{}\n", keys.join(",")));
        for p in &self.points {
            let cells: Vec<String> = p.values.iter().map(crate::report::sweep::csv_cell).collect();
            text.push_str(&format!("{},{}\n", p.index, cells.join(",")));
        }
        if !self.skipped.is_empty() {
            text.push_str(&format!(
                "# {} combinations left out by the v_h contract ([sweep] faster_than_v_h = \"skip\"):\n",
                self.skipped.len()
            ));
            for k in &self.skipped {
                let cells: Vec<String> = k.values.iter().map(crate::report::sweep::csv_cell).collect();
                text.push_str(&format!("# skipped: {}: {}\n", cells.join(","), k.reason));
            }
        }
        text
    }

    /// Total runs over all points.
    pub fn runs(&self) -> usize {
        self.points.iter().map(|p| p.plan.spec.experiment.simulations * p.plan.approaches.len()).sum()
    }
}

/// `key = value, …` of a point, for messages.
pub fn describe(axes: &[Axis], values: &[toml::Value]) -> String {
    axes.iter().zip(values).map(|(a, v)| format!("{} = {}", a.key, value_text(v))).collect::<Vec<_>>().join(", ")
}

fn where_keys_may_point() -> String {
    format!(
        "allowed: a key of the experiment ({}), an approach's parameter (approach.<name>.<param>), \
         a key of the human or robot file (human.…, robot.…), or the human or robot file itself \
         (experiment.human, experiment.robot), e.g. supervisor.reaction_time_s",
        EXPERIMENT_SECTIONS.map(|s| format!("{s}.…")).join(", ")
    )
}

/// Where a key points, checked against the base plan's documents.
fn resolve_key(plan: &Plan, key: &str) -> std::result::Result<Target, String> {
    let unknown = |why: String| format!("`{key}` {why}; {}", where_keys_may_point());
    let (head, rest) = key.split_once('.').ok_or_else(|| unknown("names no section".into()))?;
    if head == "approach" {
        let found =
            plan.approaches.iter().enumerate().find_map(|(i, a)| {
                rest.strip_prefix(&a.name).and_then(|r| r.strip_prefix('.')).map(|param| (i, a, param))
            });
        let names: Vec<&str> = plan.approaches.iter().map(|a| a.name.as_str()).collect();
        let (i, _, param) = found.ok_or_else(|| {
            unknown(format!("names no approach of the experiment (approaches: {})", names.join(", ")))
        })?;
        let steps =
            vec![Step::Key("approach".into()), Step::Index(i), Step::Key("params".into()), Step::Key(param.into())];
        return Ok(Target::Experiment(steps));
    }
    if key == "experiment.human" {
        return Ok(Target::HumanFile(vec![Step::Key("experiment".into()), Step::Key("human".into())]));
    }
    if key == "experiment.robot" {
        return Ok(Target::RobotFile(vec![Step::Key("experiment".into()), Step::Key("robot".into())]));
    }
    let steps = parse_steps(rest).ok_or_else(|| unknown("is malformed".into()))?;
    match head {
        "human" => Ok(Target::Human(steps)),
        "robot" => Ok(Target::Robot(steps)),
        s if EXPERIMENT_SECTIONS.contains(&s) => {
            let mut all = vec![Step::Key(s.into())];
            all.extend(steps);
            Ok(Target::Experiment(all))
        }
        _ => Err(unknown(format!("points into `{head}`, which a sweep cannot vary"))),
    }
}

/// The values of an axis: its `values`, or its `range` expanded.
fn axis_values(a: &AxisSpec) -> std::result::Result<Vec<toml::Value>, (&'static str, String)> {
    match (&a.values, &a.range) {
        (Some(_), Some(_)) => Err(("range", "is given together with values; allowed: one of values or range".into())),
        (None, None) => Err(("values", "is missing; allowed: values = [...] or range = [start, stop, step]".into())),
        (Some(v), None) if v.is_empty() => Err(("values", "is empty; allowed: at least one value".into())),
        (Some(v), None) => Ok(v.clone()),
        (None, Some(r)) => {
            range_values(*r).map(|v| v.into_iter().map(toml::Value::Float).collect()).map_err(|m| ("range", m))
        }
    }
}

/// Digits after the decimal point in the shortest text of `x` (None in exponent form).
fn decimals(x: f64) -> Option<usize> {
    let t = format!("{x}");
    if t.contains('e') {
        return None;
    }
    Some(t.split_once('.').map_or(0, |(_, f)| f.len()))
}

/// start, start + step, … up to stop inclusive (within 1e-9 steps), each rounded to the
/// decimals of start and step so that 0.1 steps read as 0.3, not 0.30000000000000004.
pub fn range_values([start, stop, step]: [f64; 3]) -> std::result::Result<Vec<f64>, String> {
    let shown = format!("[{start}, {stop}, {step}]");
    if !(start.is_finite() && stop.is_finite() && step.is_finite()) || step == 0.0 {
        return Err(format!("is {shown}, allowed: finite [start, stop, step] with step != 0"));
    }
    let span = (stop - start) / step;
    if span < -1e-9 {
        return Err(format!("is {shown}: step points away from stop; allowed: a step towards stop"));
    }
    let n = (span + 1e-9).floor() + 1.0;
    if n > MAX_POINTS as f64 {
        return Err(format!("is {shown}: {n} values; allowed: at most {MAX_POINTS}"));
    }
    let digits = decimals(start).zip(decimals(step)).map(|(a, b)| a.max(b));
    Ok((0..n as usize)
        .map(|i| {
            let x = start + i as f64 * step;
            digits.map_or(x, |d| format!("{x:.d$}").parse().expect("a formatted float parses"))
        })
        .collect())
}

/// The axis value indices of every point: the groups' cartesian product, the first group
/// slowest, the axes of one group paired element-wise.
fn grid_indices(axes: &[Axis]) -> std::result::Result<Vec<Vec<usize>>, (String, String)> {
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for (i, a) in axes.iter().enumerate() {
        match groups.last_mut() {
            Some(g) if axes[g[0]].group == a.group => g.push(i),
            _ => groups.push(vec![i]),
        }
    }
    for g in &groups {
        let first = &axes[g[0]];
        if let Some(&i) = g.iter().find(|&&i| axes[i].values.len() != first.values.len()) {
            return Err((
                axes[i].at.clone(),
                format!(
                    "has {} values and {} has {}; allowed: zip = true needs axes of equal length",
                    axes[i].values.len(),
                    first.at,
                    first.values.len()
                ),
            ));
        }
    }
    let lens: Vec<usize> = groups.iter().map(|g| axes[g[0]].values.len()).collect();
    let total = lens.iter().try_fold(1usize, |acc, &l| acc.checked_mul(l)).filter(|&t| t <= MAX_POINTS);
    let Some(total) = total else {
        let shown: Vec<String> = lens.iter().map(|l| l.to_string()).collect();
        return Err((
            "sweep".into(),
            format!("is a grid of {} points; allowed: at most {MAX_POINTS}", shown.join(" × ")),
        ));
    };
    Ok((0..total)
        .map(|mut p| {
            let mut idx = vec![0; axes.len()];
            for (g, &l) in groups.iter().zip(&lens).rev() {
                for &i in g {
                    idx[i] = p % l;
                }
                p /= l;
            }
            idx
        })
        .collect())
}

/// The keys and the kept points' values of the earlier sweep a `[sweep.from]` names (its
/// manifest's grid, its `objective.csv`'s J and chosen flags); errors name the key of `from`.
fn points_from(
    file: &Path,
    from: &FromSpec,
) -> std::result::Result<(Vec<String>, Vec<Vec<toml::Value>>), (String, String)> {
    let keep = |j: Option<f64>, chosen: bool| -> bool {
        match from.max_j {
            Some(max) => j.is_some_and(|j| j <= max),
            None => chosen,
        }
    };
    match (from.max_j, from.chosen) {
        (Some(_), true) | (None, false) => {
            return Err(("max_j".into(), "and chosen: give exactly one (max_j = J, or chosen = true)".into()))
        }
        (Some(m), _) if !m.is_finite() => return Err(("max_j".into(), format!("is {m}; allowed: a finite number"))),
        _ => {}
    }
    let dir = file.parent().unwrap_or(Path::new(".")).join(&from.folder);
    let missing = |what: &str, e: String| {
        (
            "folder".to_string(),
            format!(
                "`{}`: {what} ({e}); allowed: the results folder of a sweep with an objective, run first",
                dir.display()
            ),
        )
    };
    let grid = super::outputs::read_grid(&dir)
        .map_err(|e| missing("has no readable manifest", e.to_string()))?
        .ok_or_else(|| missing("holds one experiment, not a sweep", "no grid".into()))?;
    let csv_path = crate::folder::ResultsFolder::new(&dir).file(crate::folder::ResultsFolder::OBJECTIVE_CSV);
    let mut reader = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .from_path(&csv_path)
        .map_err(|e| missing("has no objective.csv", e.to_string()))?;
    let header = reader.headers().map_err(|e| missing("has an unreadable objective.csv", e.to_string()))?.clone();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| missing("has an objective.csv without a column", name.into()))
    };
    let (cp, cj, cc) = (col("point")?, col("j")?, col("chosen")?);
    let mut kept = Vec::new();
    for record in reader.records() {
        let r = record.map_err(|e| missing("has an unreadable objective.csv", e.to_string()))?;
        let point: usize = r[cp].parse().map_err(|_| missing("has a bad point index", r[cp].to_string()))?;
        let j = r[cj].parse::<f64>().ok();
        if keep(j, &r[cc] == "true") {
            let p = grid
                .point
                .iter()
                .find(|p| p.index == point)
                .ok_or_else(|| missing("lists a point its manifest does not have", point.to_string()))?;
            kept.push(p.values.clone());
        }
    }
    if kept.is_empty() {
        return Err((
            "folder".into(),
            format!(
                "`{}`: no point is kept by {}",
                dir.display(),
                match from.max_j {
                    Some(m) => format!("max_j = {m}"),
                    None => "chosen = true".into(),
                }
            ),
        ));
    }
    Ok((grid.axis.iter().map(|a| a.key.clone()).collect(), kept))
}

/// The documents a sweep edits, as TOML values with every default written out.
struct Documents {
    experiment: toml::Value,
    human: toml::Value,
    robot: toml::Value,
    human_spec: HumanFile,
    robot_spec: RobotFile,
    human_file: PathBuf,
    robot_file: PathBuf,
    experiment_dir: PathBuf,
    registry: Registry,
}

/// A deserialisation error on one line.
fn one_line(e: &toml::de::Error) -> String {
    e.to_string().split_whitespace().collect::<Vec<_>>().join(" ")
}

fn to_value<T: Serialize>(x: &T) -> toml::Value {
    toml::Value::try_from(x).expect("a parsed file serialises to TOML")
}

impl Documents {
    fn new(plan: &Plan, registry: &Registry) -> Self {
        Documents {
            experiment: to_value(&plan.spec),
            human: to_value(&plan.human.spec),
            robot: to_value(&plan.robot.spec),
            human_spec: plan.human.spec.clone(),
            robot_spec: plan.robot.spec.clone(),
            human_file: plan.human_file.clone(),
            robot_file: plan.robot_file.clone(),
            experiment_dir: plan.file.parent().unwrap_or(Path::new(".")).to_path_buf(),
            registry: registry.clone(),
        }
    }

    /// Whether the key of `target` exists in its document.
    fn check_key(&self, target: &Target) -> std::result::Result<(), String> {
        let (mut doc, steps) = self.document(target);
        slot(&mut doc, steps).map(|_| ())
    }

    fn document<'a>(&self, target: &'a Target) -> (toml::Value, &'a [Step]) {
        match target {
            Target::Experiment(s) => (self.experiment.clone(), s),
            Target::HumanFile(s) | Target::RobotFile(s) => (self.experiment.clone(), s),
            Target::Human(s) => (self.human.clone(), s),
            Target::Robot(s) => (self.robot.clone(), s),
        }
    }

    /// Puts `value` at `steps` of a copy of the target document and checks that the result
    /// still parses; returns the value as stored (integers widened where a float is expected).
    fn check_value(&self, target: &Target, value: toml::Value) -> std::result::Result<toml::Value, String> {
        let (mut doc, steps) = self.document(target);
        let stored = put(&mut doc, steps, value)?;
        let fits = |e: toml::de::Error| format!("{} does not fit: {}", value_text(&stored), one_line(&e));
        match target {
            Target::Experiment(steps) => {
                let spec = doc.try_into::<ExperimentFile>().map_err(fits)?;
                // An approach parameter is checked by the strategy's own parameter type.
                if let [Step::Key(a), Step::Index(i), Step::Key(p), Step::Key(_)] = &steps[..] {
                    if a == "approach" && p == "params" {
                        let approach = &spec.approach[*i];
                        self.registry.build(&approach.strategy, &approach.params).map_err(|m| {
                            format!(
                                "{} does not fit strategy {} of approach {}: {m}",
                                value_text(&stored),
                                approach.strategy,
                                approach.name
                            )
                        })?;
                    }
                }
            }
            Target::HumanFile(_) => {
                let rel =
                    stored.as_str().ok_or_else(|| format!("{} is not a file name (a string)", value_text(&stored)))?;
                crate::human::HumanModel::from_file(&self.experiment_dir.join(rel))
                    .map_err(|e| format!("{} names a human file that cannot be used: {e}", value_text(&stored)))?;
            }
            Target::RobotFile(_) => {
                let rel =
                    stored.as_str().ok_or_else(|| format!("{} is not a file name (a string)", value_text(&stored)))?;
                crate::robot::RobotModel::from_file(&self.experiment_dir.join(rel))
                    .map_err(|e| format!("{} names a robot file that cannot be used: {e}", value_text(&stored)))?;
            }
            Target::Human(_) => doc.try_into::<HumanFile>().map(|_| ()).map_err(fits)?,
            Target::Robot(_) => doc.try_into::<RobotFile>().map(|_| ()).map_err(fits)?,
        }
        Ok(stored)
    }

    /// The plan of one point: the documents with its values put in place, then validated.
    fn point_plan(&self, file: &Path, axes: &[Axis], values: &[toml::Value]) -> Result<Plan> {
        let mut exp = self.experiment.clone();
        let (mut human, mut robot) = (None, None);
        let mut human_file = self.human_file.clone();
        let mut robot_file = self.robot_file.clone();
        // A point's human and robot files first: the point's `human.…` and `robot.…` values
        // edit those files.
        for (a, v) in axes.iter().zip(values) {
            if let Target::HumanFile(s) = &a.target {
                put(&mut exp, s, v.clone()).expect("the experiment names its human");
                human_file = self.experiment_dir.join(v.as_str().expect("checked to be a file name"));
                let spec: HumanFile = crate::error::read_toml(&human_file)?;
                human = Some(to_value(&spec));
            }
            if let Target::RobotFile(s) = &a.target {
                put(&mut exp, s, v.clone()).expect("the experiment names its robot");
                robot_file = self.experiment_dir.join(v.as_str().expect("checked to be a file name"));
                let spec: RobotFile = crate::error::read_toml(&robot_file)?;
                robot = Some(to_value(&spec));
            }
        }
        for (a, v) in axes.iter().zip(values) {
            let put_in = |doc: &mut toml::Value, steps: &[Step]| {
                put(doc, steps, v.clone()).expect("every axis value was put in place alone")
            };
            match &a.target {
                Target::Experiment(s) => put_in(&mut exp, s),
                Target::HumanFile(_) | Target::RobotFile(_) => v.clone(),
                Target::Human(s) => put_in(human.get_or_insert_with(|| self.human.clone()), s),
                Target::Robot(s) => put_in(robot.get_or_insert_with(|| self.robot.clone()), s),
            };
        }
        let (robot_file, human_file) = (&robot_file, &human_file);
        let parse = |path: &Path, e: toml::de::Error| Error::Parse { file: path.into(), message: one_line(&e) };
        let spec: ExperimentFile = exp.try_into().map_err(|e| parse(file, e))?;
        let human = match human {
            Some(h) => h.try_into::<HumanFile>().map_err(|e| parse(human_file, e))?,
            None => self.human_spec.clone(),
        };
        let robot = match robot {
            Some(r) => r.try_into::<RobotFile>().map_err(|e| parse(robot_file, e))?,
            None => self.robot_spec.clone(),
        };
        Plan::from_spec_any_human(file, spec, Some(robot), Some(human), &self.registry)
    }
}

/// Whether loading a point failed because its human cannot keep within his walking speed (a
/// `within-speed` turn that does not fit): a break of the v_h contract, like a human faster
/// than v_h.
fn breaks_speed_contract(e: &Error) -> bool {
    matches!(e, Error::Invalid { key, .. } if key == "motion.turn")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_include_stop_and_read_as_written() {
        assert_eq!(range_values([0.0, 0.3, 0.1]).unwrap(), vec![0.0, 0.1, 0.2, 0.3]);
        assert_eq!(range_values([0.0, 9.5, 0.5]).unwrap().len(), 20);
        assert_eq!(range_values([1.0, 0.0, -0.5]).unwrap(), vec![1.0, 0.5, 0.0]);
        assert_eq!(range_values([2.0, 2.0, 1.0]).unwrap(), vec![2.0]);
        assert!(range_values([0.0, 1.0, -0.1]).is_err());
        assert!(range_values([0.0, 1.0, 0.0]).is_err());
        assert!(range_values([0.0, 1.0e6, 1.0]).is_err());
    }
}
