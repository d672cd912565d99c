//! Approach (1), the paper's proposal: the stop time minimising eq. (6),
//! `w0·t_s + w1·|t_s − t_s,prev|`, over the feasible set of eq. (7) within
//! [t_s,min, t_s,wc]; directed zones (eq. 9). Falls back to t_s,wc when nothing is feasible.
//!
//! The paper solves this 1-D problem with a 10-iteration SQP. Here it is solved exactly up to
//! `tolerance_s`: the stop times whose stop keeps the joints within their limits are computed
//! exactly first (a union of intervals, no dynamics needed); inside each, torque feasibility
//! is evaluated on a bracketing grid of `bracket_points`; every change between infeasible and
//! feasible is located to within the tolerance (by a secant on the load of the sample that
//! violates, certified by one feasible and one infeasible stop `tolerance_s` apart, with
//! bisection as the fallback); the convex, piecewise-linear objective is then minimised over
//! the resulting intervals. Assumption, checked against a dense scan in
//! `tests/strategies.rs`: no island of *torque* feasibility is narrower than the grid spacing
//! (the joint limits, which do make narrow islands, are handled exactly).
//!
//! Weights: with w1 ≤ w0 the objective increases with t_s everywhere, so the optimum is the
//! smallest feasible t_s whatever t_s,prev is — the penalty cannot change it. Only w1 > w0 makes
//! the optimum stick to t_s,prev (smoother zones, larger on average).

use serde::Deserialize;

use super::{parse_params, Decision, DecisionContext, StopStrategy, StrategyEntry};
use crate::safety::stop::{joint_limit_intervals, StopFamily};

/// Rounds of the secant search before it falls back to bisection.
const SECANT_ROUNDS: usize = 8;

/// A stop time whose stop is infeasible, with a sample that violates there and its load.
#[derive(Debug, Clone, Copy)]
struct Infeasible {
    t: f64,
    sample: usize,
    load: f64,
}

/// What an unfinished secant search knows: the infeasible stop time nearest the change and the
/// nearest feasible one, if it found one.
type Bracket = (Infeasible, Option<f64>);

/// Registry entry.
pub const ENTRY: StrategyEntry = StrategyEntry {
    name: "optimal",
    description: "approach (1): exact minimiser of eq. (6) subject to eq. (7); directed zones (eq. 9)",
    parameters: PARAMETERS,
    build,
};

fn build(table: &toml::Table) -> Result<Box<dyn StopStrategy>, String> {
    build_with(table, StopFamily::ReturnToStart)
}

/// The parameters `optimal` and `free-final` share.
pub const PARAMETERS: &[(&str, &str)] = &[
    ("w0", "weight of t_s in eq. (6) (default 1.0)"),
    ("w1", "weight of |t_s - t_s,prev| in eq. (6) (default 0.5; any w1 <= w0 gives the smallest feasible t_s)"),
    ("tolerance_s", "bisection tolerance on t_s in seconds (default 1e-4)"),
    ("bracket_points", "points of the bracketing grid over [t_s,min, t_s,wc] (default 8)"),
];

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Params {
    #[serde(default = "default_w0")]
    w0: f64,
    #[serde(default = "default_w1")]
    w1: f64,
    #[serde(default = "default_tolerance")]
    tolerance_s: f64,
    #[serde(default = "default_bracket")]
    bracket_points: usize,
}

fn default_w0() -> f64 {
    1.0
}
fn default_w1() -> f64 {
    0.5
}
fn default_tolerance() -> f64 {
    1e-4
}
fn default_bracket() -> usize {
    8
}

/// Builds the optimiser over the stops of `family` from its parameter table.
pub fn build_with(table: &toml::Table, family: StopFamily) -> Result<Box<dyn StopStrategy>, String> {
    let p: Params = parse_params(table)?;
    for (key, v) in [("w0", p.w0), ("w1", p.w1)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(format!("key `{key}`: is {v}, allowed: a finite weight >= 0"));
        }
    }
    if !(p.tolerance_s.is_finite() && p.tolerance_s > 0.0 && p.tolerance_s < 0.1) {
        return Err(format!("key `tolerance_s`: is {}, allowed: 0 < tolerance_s < 0.1", p.tolerance_s));
    }
    if !(2..=1000).contains(&p.bracket_points) {
        return Err(format!("key `bracket_points`: is {}, allowed: 2..=1000", p.bracket_points));
    }
    Ok(Box::new(Optimal { w0: p.w0, w1: p.w1, tolerance_s: p.tolerance_s, bracket_points: p.bracket_points, family }))
}

/// The optimal-stop-time strategy over the stops of one family (approach (1): the paper's).
#[derive(Debug, Clone)]
pub struct Optimal {
    /// Weight of t_s.
    pub w0: f64,
    /// Weight of |t_s − t_s,prev|.
    pub w1: f64,
    /// Bisection tolerance \[s\].
    pub tolerance_s: f64,
    /// Bracketing grid size.
    pub bracket_points: usize,
    /// The stops searched (t_s is the only unknown: q_f follows from it).
    pub family: StopFamily,
}

impl Default for Optimal {
    fn default() -> Self {
        Optimal {
            w0: default_w0(),
            w1: default_w1(),
            tolerance_s: default_tolerance(),
            bracket_points: default_bracket(),
            family: StopFamily::ReturnToStart,
        }
    }
}

impl Optimal {
    fn feasible(&self, ctx: &mut DecisionContext<'_>, t_s: f64) -> bool {
        ctx.feasible_in(self.family, t_s)
    }

    /// The feasibility check of `t_s`, visiting sample `first` first when given.
    fn check(&self, ctx: &mut DecisionContext<'_>, t_s: f64, first: Option<usize>) -> Result<(), Infeasible> {
        ctx.check_in(self.family, t_s, first).map_err(|v| Infeasible { t: t_s, sample: v.sample, load: v.load })
    }

    /// The feasibility change next to the infeasible `a`, on the side of `limit` and not beyond
    /// it (nor beyond `b`, a feasible stop time, when known): a feasible stop time with an
    /// infeasible one within the tolerance towards `a`. Each round takes the load of `a`'s
    /// violating sample at `x` (a first guess, then the known stop time nearest the change) and
    /// at a second stop time a few tolerances from it, and finds where the secant through the
    /// two reaches 1 in 1/t_s, in which a stop's torques are nearly linear (its accelerations
    /// scale with 1/t_s and 1/t_s²): one or two dynamics evaluations. It then certifies the
    /// estimate by checking a stop time a quarter tolerance beyond it (feasible, expected) and
    /// one just under a tolerance before that (infeasible, expected: usually one evaluation,
    /// the samples visited from the one that violated). An estimate that misses moves `a` (to
    /// the sample that binds there, often a neighbour) or `b`; after [`SECANT_ROUNDS`] rounds it
    /// returns what it knows.
    fn secant(
        &self,
        ctx: &mut DecisionContext<'_>,
        mut a: Infeasible,
        mut b: Option<f64>,
        mut x: f64,
        limit: f64,
    ) -> Result<f64, Bracket> {
        let tol = self.tolerance_s;
        let dir = if limit > a.t { 1.0 } else { -1.0 };
        let beyond = |t: f64, from: f64| (t - from) * dir > 0.0;
        // The last load of `a`'s violating sample evaluated, (t_s, load).
        let mut last = (a.t, a.load);
        for _ in 0..SECANT_ROUNDS {
            if let Some(b) = b.filter(|b| (b - a.t).abs() <= tol) {
                return Ok(b);
            }
            let far = b.unwrap_or(limit);
            let rho = if x == last.0 { last.1 } else { ctx.load_in(self.family, x, a.sample).ratio };
            if !(0.5 * tol..=8.0 * tol).contains(&(x - last.0).abs()) {
                let near = if beyond(x, a.t + dir * 4.0 * tol) { x - dir * 4.0 * tol } else { x + dir * 4.0 * tol };
                last = (near, ctx.load_in(self.family, near, a.sample).ratio);
            }
            if !(rho.is_finite() && last.1.is_finite()) || rho == last.1 {
                break;
            }
            let (u_last, u_x) = (1.0 / last.0, 1.0 / x);
            let guess = 1.0 / (u_x + (1.0 - rho) * (u_last - u_x) / (last.1 - rho));
            last = (x, rho);
            if !(guess.is_finite() && beyond(guess, a.t)) {
                break;
            }
            let p_f = if beyond(guess + dir * 0.25 * tol, far) { far } else { guess + dir * 0.25 * tol };
            if Some(p_f) != b {
                // b becomes p_f, or p_i below if that is feasible too.
                if let Err(v) = self.check(ctx, p_f, Some(a.sample)) {
                    if p_f == limit {
                        // Infeasible up to the limit: the change is not on this side.
                        return Err((v, b));
                    }
                    a = v;
                    (x, last) = (v.t, (v.t, v.load));
                    continue;
                }
            }
            let p_i = p_f - dir * 0.99 * tol;
            if !beyond(p_i, a.t) {
                return Ok(p_f);
            }
            match self.check(ctx, p_i, Some(a.sample)) {
                Err(_) => return Ok(p_f),
                Ok(()) => {
                    b = Some(p_i);
                    x = p_i;
                }
            }
        }
        Err((a, b))
    }

    /// The feasible end of a feasibility change between the infeasible `a` and the feasible
    /// `b`, within the tolerance of the change: the secant search, bisection if it does not
    /// finish.
    fn refine(&self, ctx: &mut DecisionContext<'_>, a: Infeasible, b: f64) -> f64 {
        match self.secant(ctx, a, Some(b), b, b) {
            Ok(t) => t,
            Err((a, b_found)) => self.bisect(ctx, a.t, b_found.unwrap_or(b), true),
        }
    }

    fn objective(&self, t: f64, t_prev: f64) -> f64 {
        self.w0 * t + self.w1 * (t - t_prev).abs()
    }

    /// Refines a feasibility change between `a` and `b` (feasible at `b` iff `b_feasible`);
    /// returns the feasible end, within the tolerance of the boundary.
    fn bisect(&self, ctx: &mut DecisionContext<'_>, mut a: f64, mut b: f64, b_feasible: bool) -> f64 {
        // Invariant: `a` has the other feasibility than `b`.
        while (b - a).abs() > self.tolerance_s {
            let mid = 0.5 * (a + b);
            if self.feasible(ctx, mid) == b_feasible {
                b = mid;
            } else {
                a = mid;
            }
        }
        if b_feasible {
            b
        } else {
            a
        }
    }

    /// Narrows a bracket [`lo` infeasible, `hi` feasible] from one end, probing in steps that
    /// grow fourfold from 4× the tolerance (t_s typically moves ~1 ms per tick): downwards
    /// from `hi` (`direction` −1) or upwards from `lo` (+1; `hi` is then only an upper bound,
    /// returned unchanged if no probe below it is feasible).
    fn gallop(&self, ctx: &mut DecisionContext<'_>, mut lo: f64, mut hi: f64, direction: f64) -> (f64, f64) {
        let mut step = 4.0 * self.tolerance_s;
        while hi - lo > step {
            let c = if direction < 0.0 { hi - step } else { lo + step };
            match (self.feasible(ctx, c), direction < 0.0) {
                (true, true) => hi = c,
                (false, true) => return (c, hi),
                (true, false) => return (lo, c),
                (false, false) => lo = c,
            }
            step *= 4.0;
        }
        (lo, hi)
    }

    /// The minimiser of eq. (6) over the feasible set, or None when nothing is feasible. The
    /// stop times that keep the joints within their limits are found exactly first
    /// ([`joint_limit_intervals`], no dynamics); torque feasibility is searched inside each of
    /// those intervals on a grid of its own.
    pub fn minimise(&self, ctx: &mut DecisionContext<'_>, t_prev: f64) -> Option<f64> {
        let p = ctx.params;
        let intervals = joint_limit_intervals(
            ctx.model,
            self.family,
            ctx.stop_start(),
            p.stop_time_min_s,
            p.stop_time_worst_case_s,
            p.feasibility_samples,
        );
        if self.w1 <= self.w0 {
            // Increasing objective: the smallest feasible t_s, in the first interval that has one.
            return intervals.iter().find_map(|&(lo, hi)| self.smallest_in(ctx, lo, hi, t_prev));
        }
        let mut best: Option<(f64, f64)> = None;
        for &(lo, hi) in &intervals {
            if let Some(t) = self.closest_in(ctx, lo, hi, t_prev) {
                let f = self.objective(t, t_prev);
                if best.is_none_or(|(_, fb)| f < fb) {
                    best = Some((t, f));
                }
            }
        }
        best.map(|(t, _)| t)
    }

    /// The bracketing grid of `bracket_points` over [lo, hi] (its two ends if it is shorter
    /// than the tolerance). An end that a joint limit sets is moved 1 ns inwards, where the
    /// sampled positions are inside the limit by ~1e-10 rad rather than on it to within rounding.
    fn grid(&self, ctx: &DecisionContext<'_>, lo: f64, hi: f64) -> impl Iterator<Item = f64> {
        const INSET_S: f64 = 1e-9;
        let (t_min, t_wc) = (ctx.params.stop_time_min_s, ctx.params.stop_time_worst_case_s);
        let (lo, hi) = if hi - lo > 2.0 * INSET_S {
            (if lo > t_min { lo + INSET_S } else { lo }, if hi < t_wc { hi - INSET_S } else { hi })
        } else {
            (lo, hi)
        };
        let short = hi - lo <= self.tolerance_s;
        let m = if short { 2 } else { self.bracket_points };
        (0..m).map(move |i| if short && i == 1 { hi } else { lo + (hi - lo) * i as f64 / (m - 1) as f64 })
    }

    /// The smallest feasible t_s in [lo, hi]. Scans the grid upwards; in the cell that holds
    /// t_s,prev, first searches the change from the cell's infeasible end with t_s,prev as the
    /// secant's first guess (t_s moves little from tick to tick), then probes t_s,prev.
    fn smallest_in(&self, ctx: &mut DecisionContext<'_>, lo: f64, hi: f64, t_prev: f64) -> Option<f64> {
        let mut below: Option<Infeasible> = None;
        for t in self.grid(ctx, lo, hi) {
            let Some(a) = below else {
                match self.check(ctx, t, None) {
                    Ok(()) => return Some(t),
                    Err(v) => below = Some(v),
                }
                continue;
            };
            if a.t < t_prev && t_prev < t {
                match self.secant(ctx, a, None, t_prev, t) {
                    Ok(found) => return Some(found),
                    Err((a, Some(b))) => return Some(self.bisect(ctx, a.t, b, true)),
                    Err((a, None)) if a.t == t => {
                        below = Some(a);
                        continue;
                    }
                    Err((_, None)) => {}
                }
                let (lo, hi) = if self.feasible(ctx, t_prev) {
                    self.gallop(ctx, a.t, t_prev, -1.0)
                } else {
                    match self.gallop(ctx, t_prev, t, 1.0) {
                        (lo, hi) if hi < t => (lo, hi),
                        (lo, _) => match self.check(ctx, t, None) {
                            Ok(()) => (lo, t),
                            Err(v) => {
                                below = Some(v);
                                continue;
                            }
                        },
                    }
                };
                return Some(self.bisect(ctx, lo, hi, true));
            }
            match self.check(ctx, t, Some(a.sample)) {
                Ok(()) => return Some(self.refine(ctx, a, t)),
                Err(v) => below = Some(v),
            }
        }
        None
    }

    /// The feasible t_s in [lo, hi] closest to t_s,prev (the objective decreases below t_s,prev
    /// and increases above it): map the feasible sub-intervals, take the best point of each.
    fn closest_in(&self, ctx: &mut DecisionContext<'_>, lo: f64, hi: f64, t_prev: f64) -> Option<f64> {
        let mut points: Vec<f64> = self.grid(ctx, lo, hi).collect();
        let prev = t_prev.clamp(lo, hi);
        if let Err(at) = points.binary_search_by(|p| p.total_cmp(&prev)) {
            points.insert(at, prev);
        }
        let checks: Vec<Result<(), Infeasible>> = points.iter().map(|&t| self.check(ctx, t, None)).collect();
        let feasible = |j: usize| checks[j].is_ok();
        let mut best: Option<(f64, f64)> = None;
        let mut start = None;
        for i in 0..points.len() {
            if feasible(i) && start.is_none() {
                start = Some(match i {
                    0 => points[0],
                    _ => self.refine(ctx, checks[i - 1].expect_err("infeasible before"), points[i]),
                });
            }
            let closes = feasible(i) && (i + 1 == points.len() || !feasible(i + 1));
            if closes {
                let end = match checks.get(i + 1) {
                    Some(&Err(after)) => self.refine(ctx, after, points[i]),
                    _ => points[i],
                };
                let lo = start.take().expect("an interval opened before it closes");
                let t = prev.clamp(lo, end);
                let f = self.objective(t, t_prev);
                if best.is_none_or(|(_, fb)| f < fb) {
                    best = Some((t, f));
                }
            }
        }
        best.map(|(t, _)| t)
    }
}

impl StopStrategy for Optimal {
    fn decide(&self, ctx: &mut DecisionContext<'_>) -> Decision {
        let t_wc = ctx.params.stop_time_worst_case_s;
        let t_prev = ctx.previous.map_or(t_wc, |d| d.stop_time_s());
        let found = self.minimise(ctx, t_prev);
        let stop = match found {
            Some(t) => ctx.stop(self.family, t),
            None => ctx.fallback_stop(self.family),
        };
        ctx.decision(stop, ctx.zone_radii(&stop, true), Some(found.is_some()))
    }
}
