//! The one loader of experiment files: a file with or without `[sweep]`, its strategies
//! resolved in a [`Registry`] (the built-in one, or one with a user's own strategies added).

use std::path::Path;

use super::plan::Plan;
use super::spec::ExperimentFile;
use super::sweep::Sweep;
use crate::error::{read_toml, Error, Result};
use crate::safety::strategies::Registry;

/// What a loaded experiment file is: one plan, or a sweep of plans.
pub enum Experiment {
    /// A file without `[sweep]`.
    Single(Box<Plan>),
    /// A file with `[sweep]`.
    Sweep(Sweep),
}

impl Experiment {
    /// Loads an experiment file with or without a `[sweep]`, with the built-in strategies.
    pub fn load(file: &Path) -> Result<Experiment> {
        Experiment::load_with(file, &Registry::builtin())
    }

    /// Loads an experiment file with or without a `[sweep]`, resolving its strategies in
    /// `registry`.
    pub fn load_with(file: &Path, registry: &Registry) -> Result<Experiment> {
        let spec: ExperimentFile = read_toml(file)?;
        match spec.sweep.clone() {
            None => Ok(Experiment::Single(Box::new(Plan::from_spec(file, spec, None, None, registry)?))),
            Some(sweep) => Ok(Experiment::Sweep(Sweep::expand(file, spec, &sweep, registry)?)),
        }
    }

    /// The experiment file it was loaded from.
    pub fn file(&self) -> &Path {
        match self {
            Experiment::Single(p) => &p.file,
            Experiment::Sweep(s) => &s.file,
        }
    }

    /// The experiment's name.
    pub fn name(&self) -> &str {
        match self {
            Experiment::Single(p) => &p.spec.experiment.name,
            Experiment::Sweep(s) => &s.base.experiment.name,
        }
    }

    /// Adds an approach after the file's to the experiment — to its plan, or to a sweep's base
    /// (whose manifest the reports read) and every point — as one more `[[approach]]` of the
    /// file would be ([`Plan::add_approach`]), its strategy resolved in `registry`.
    pub fn add_approach(&mut self, approach: super::spec::ApproachSpec, registry: &Registry) -> Result<()> {
        match self {
            Experiment::Single(plan) => plan.add_approach(approach, registry),
            Experiment::Sweep(sweep) => {
                for p in &mut sweep.points {
                    p.plan.add_approach(approach.clone(), registry)?;
                }
                sweep.base.approach.push(approach);
                Ok(())
            }
        }
    }

    /// Sets the number of simulations of every plan (`run --simulations`): 1 to
    /// [`super::plan::MAX_SIMULATIONS`] (a pinned task beyond the count is not run).
    pub fn set_simulations(&mut self, n: usize) -> Result<()> {
        let max = super::plan::MAX_SIMULATIONS;
        if !(1..=max).contains(&n) {
            return Err(Error::invalid(self.file(), "--simulations", format!("is {n}, allowed: 1..={max}")));
        }
        match self {
            Experiment::Single(plan) => plan.spec.experiment.simulations = n,
            Experiment::Sweep(sweep) => {
                sweep.base.experiment.simulations = n;
                for p in &mut sweep.points {
                    p.plan.spec.experiment.simulations = n;
                }
            }
        }
        Ok(())
    }

    /// Sets the master seed of every run (every point's, for a sweep): simulation i's task then
    /// depends on (seed, i). Refused for a sweep over `experiment.seed`.
    pub fn set_seed(&mut self, seed: u64) -> Result<()> {
        match self {
            Experiment::Single(plan) => plan.spec.experiment.seed = seed,
            Experiment::Sweep(sweep) => {
                if sweep.axes.iter().any(|a| a.key == "experiment.seed") {
                    return Err(Error::invalid(
                        &sweep.file,
                        "experiment.seed",
                        "is an axis of this sweep; allowed: set it per point in [sweep]".to_string(),
                    ));
                }
                sweep.base.experiment.seed = seed;
                for p in &mut sweep.points {
                    p.plan.spec.experiment.seed = seed;
                }
            }
        }
        Ok(())
    }

    /// Sets the simulated time after which an unfinished run is a timeout \[s\]. Only a shorter
    /// timeout than the file's: the human's v_h contract was checked over the file's.
    pub fn set_timeout_s(&mut self, timeout_s: f64) -> Result<()> {
        if let Experiment::Sweep(sweep) = self {
            if sweep.axes.iter().any(|a| a.key == "experiment.timeout_s") {
                return Err(Error::invalid(
                    &sweep.file,
                    "experiment.timeout_s",
                    "is an axis of this sweep; allowed: set it per point in [sweep]".to_string(),
                ));
            }
        }
        let mut plans: Vec<&mut Plan> = match self {
            Experiment::Single(plan) => vec![plan.as_mut()],
            Experiment::Sweep(sweep) => sweep.points.iter_mut().map(|p| &mut p.plan).collect(),
        };
        let checked = plans.iter().map(|p| p.spec.experiment.timeout_s).fold(f64::INFINITY, f64::min);
        if !(timeout_s.is_finite() && timeout_s > 0.0 && timeout_s <= checked) {
            let file = plans.first().map(|p| p.file.clone()).unwrap_or_default();
            return Err(Error::invalid(
                file,
                "experiment.timeout_s",
                format!(
                    "is {timeout_s}; allowed: more than 0 and at most {checked} s (the human's v_h contract was \
                     checked over the file's timeout: a longer one goes in the file)"
                ),
            ));
        }
        for p in &mut plans {
            p.spec.experiment.timeout_s = timeout_s;
        }
        if let Experiment::Sweep(sweep) = self {
            sweep.base.experiment.timeout_s = timeout_s;
        }
        Ok(())
    }

    /// The warning about a human faster than the supervisor's v_h
    /// ([`Plan::human_faster_than_assumed`]); for a sweep, how many points it holds for and the
    /// fastest of them.
    pub fn human_speed_warning(&self) -> Option<String> {
        match self {
            Experiment::Single(plan) => plan.human_faster_than_assumed().map(|f| plan.speed_warning_text("", f)),
            Experiment::Sweep(sweep) => {
                let faster: Vec<(usize, (f64, f64))> = sweep
                    .points
                    .iter()
                    .filter_map(|p| p.plan.human_faster_than_assumed().map(|f| (p.index, f)))
                    .collect();
                // The fastest point; the first of equals.
                let &(k, fastest) = faster.iter().fold(None, |best: Option<&(usize, (f64, f64))>, p| match best {
                    Some(b) if b.1 .0 >= p.1 .0 => Some(b),
                    _ => Some(p),
                })?;
                let scope = format!("{} of the {} points; the fastest, point {k}: ", faster.len(), sweep.points.len());
                Some(sweep.points[k].plan.speed_warning_text(&scope, fastest))
            }
        }
    }
}
