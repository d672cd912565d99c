//! The objective of a sweep as written in its experiment file (`[sweep.objective]`), read by
//! the experiment loader and evaluated by [`super::objective`].

use serde::{Deserialize, Serialize};

/// `[sweep.objective]`: J = Σ ((mean − target) / scale)² over the `[[sweep.objective.mean]]`
/// terms + Σ (share / scale)² over the `[[sweep.objective.share_not]]` terms, all over one
/// approach's runs at a point. A point where any of its runs timed out or diverged has no J; a run
/// the robot's safety layer faulted is left out of every term (as out of every mean).
/// The chosen point has the smallest J; a tie goes to the lowest point index (list each
/// axis's preferred value first).
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ObjectiveSpec {
    /// The approach whose runs J is taken over.
    pub approach: String,
    /// The axis drawn along x in `objective.png` (one line per combination of the others).
    pub x: String,
    /// Mean terms.
    #[serde(default)]
    pub mean: Vec<MeanTerm>,
    /// Share terms.
    #[serde(default)]
    pub share_not: Vec<ShareTerm>,
    /// `[[sweep.objective.share]]`: ((share of runs whose metric = value − target) / scale)².
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub share: Vec<ShareEqTerm>,
    /// A key of the sweep: one point is chosen per value of it (e.g. per restart rule).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub per: Option<String>,
}

/// Which runs of a point a term is taken over: an approach (the objective's unless named) and
/// optionally the simulations `sims = [first, last]` (inclusive). Each term struct spells the
/// two fields itself (serde's `flatten` does not combine with `deny_unknown_fields`); this view
/// gives them one reading.
#[derive(Debug, Clone, Copy)]
pub struct TermRuns<'a> {
    /// The approach, if the term names one.
    pub approach: Option<&'a str>,
    /// First and last simulation, if the term names them.
    pub sims: Option<[usize; 2]>,
}

impl TermRuns<'_> {
    /// The approach the term is taken over.
    pub fn approach<'b>(&'b self, objective: &'b ObjectiveSpec) -> &'b str {
        self.approach.unwrap_or(&objective.approach)
    }

    /// Whether the run of `approach` on simulation `sim` is among the term's.
    pub fn takes(&self, objective: &ObjectiveSpec, approach: &str, sim: usize) -> bool {
        approach == self.approach(objective) && self.sims.is_none_or(|[a, b]| (a..=b).contains(&sim))
    }

    /// Suffix of the term's column names: empty for the objective's approach over every run.
    pub fn suffix(&self) -> String {
        let mut s = String::new();
        if let Some(a) = self.approach {
            s.push_str(&format!("_approach{a}"));
        }
        if let Some([a, b]) = self.sims {
            s.push_str(&format!("_sims{a}-{b}"));
        }
        s
    }
}

/// The runs of each kind of term.
macro_rules! term_runs {
    ($($t:ty),*) => {$(
        impl $t {
            /// The runs this term is taken over.
            pub fn runs(&self) -> TermRuns<'_> {
                TermRuns { approach: self.approach.as_deref(), sims: self.sims }
            }
        }
    )*};
}
term_runs!(MeanTerm, ShareTerm, ShareEqTerm);

/// `((share of runs whose metric = value − target) / scale)²`.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ShareEqTerm {
    /// A column of `runs.csv`.
    pub metric: crate::metrics::Metric,
    /// The value counted.
    pub value: f64,
    /// Target share (0..1).
    #[serde(default)]
    pub target: f64,
    /// Scale of the share (0..1).
    pub scale: f64,
    /// The approach it is taken over; the objective's if absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub approach: Option<String>,
    /// First and last simulation index (inclusive) it is taken over; every one if absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sims: Option<[usize; 2]>,
}

/// `((mean of metric − target) / scale)²`.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MeanTerm {
    /// A column of `runs.csv`.
    pub metric: crate::metrics::Metric,
    /// Target mean.
    pub target: f64,
    /// Scale (e.g. the target's standard deviation).
    pub scale: f64,
    /// The approach it is taken over; the objective's if absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub approach: Option<String>,
    /// First and last simulation index (inclusive) it is taken over; every one if absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sims: Option<[usize; 2]>,
}

/// `(share of runs whose metric ≠ value / scale)²`.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ShareTerm {
    /// A column of `runs.csv`.
    pub metric: crate::metrics::Metric,
    /// The value every run should have.
    pub value: f64,
    /// Scale of the share (0..1).
    pub scale: f64,
    /// The approach it is taken over; the objective's if absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub approach: Option<String>,
    /// First and last simulation index (inclusive) it is taken over; every one if absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sims: Option<[usize; 2]>,
}
