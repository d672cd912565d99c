//! The validated experiment plan: every file loaded, every value checked, every path resolved.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::spec::{ApproachSpec, ExperimentFile};
use crate::error::{Error, Result, Validate};
use crate::human::model::spec::HumanFile;
use crate::human::HumanModel;
use crate::robot::model::spec::RobotFile;
use crate::robot::RobotModel;
use crate::safety::strategies::{Registry, StopStrategy};
use crate::sim::EpisodeSetup;

/// Most simulations an experiment may ask for.
pub const MAX_SIMULATIONS: usize = 1_000_000;
/// Longest simulated time a run may be given \[s\].
pub const MAX_TIMEOUT_S: f64 = 3600.0;
/// Relative excess of the human's fastest point over v_h below which no warning is given (the
/// finite differences of the 1 ms samples resolve ~1e-6; a path walked at v_h reads 1.6000…).
pub use crate::human::pose::SPEED_RESOLUTION as HUMAN_SPEED_RESOLUTION;
pub use crate::trajectory::task::MAX_WAYPOINTS;

/// One approach, ready to run.
pub struct Approach {
    /// Name in results.
    pub name: String,
    /// Strategy name.
    pub strategy_name: String,
    /// The strategy.
    pub strategy: Box<dyn StopStrategy>,
}

/// A validated experiment.
pub struct Plan {
    /// The experiment file.
    pub file: PathBuf,
    /// The parsed file (written, resolved, into the manifest).
    pub spec: ExperimentFile,
    /// The robot.
    pub robot: RobotModel,
    /// The human.
    pub human: HumanModel,
    /// Resolved robot file.
    pub robot_file: PathBuf,
    /// Resolved human file.
    pub human_file: PathBuf,
    /// The approaches, in file order.
    pub approaches: Vec<Approach>,
    /// The controller's gains, one per joint of the robot (`spec.controller` as written, the
    /// defaults filled in).
    pub controller: crate::sim::ControllerSpec,
    /// The sweep point this plan is, if it is one.
    pub point: Option<PointRecord>,
    /// The human's fastest capsule point over every instant a run can reach against the
    /// supervisor's v_h (computed once when the plan is validated).
    pub human_speed: HumanSpeedRecord,
    /// The body regions' limits contacts are judged by (`[pfl] regions`, else the shipped ones).
    pub pfl: crate::safety::pfl::PflLimits,
    /// The regions file named by `[pfl] regions`, resolved (None: the shipped regions).
    pub pfl_file: Option<PathBuf>,
}

/// Which point of a sweep a plan is: written into its manifest.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct PointRecord {
    /// Index in the sweep's grid.
    pub index: usize,
    /// The swept keys and their values at this point.
    pub values: toml::Table,
}

/// What the manifest records: the resolved plan and provenance.
#[derive(Debug, Serialize)]
pub struct Manifest<'a> {
    /// Provenance.
    pub provenance: Provenance,
    /// The sweep point, for a point of a sweep.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub point: Option<&'a PointRecord>,
    /// The experiment as run (paths resolved).
    pub experiment: &'a ExperimentFile,
    /// The robot as loaded.
    pub robot: &'a crate::robot::model::spec::RobotFile,
    /// The human as loaded.
    pub human: &'a crate::human::model::spec::HumanFile,
    /// The other people of the cell as loaded (`[cell] others`), in order.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub others: Vec<&'a crate::human::model::spec::HumanFile>,
    /// The human's fastest point against the supervisor's v_h.
    pub human_speed: HumanSpeedRecord,
    /// The sensing's bound on ξ, with `[perception]` or `xi_m = "from-perception"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub perception: Option<PerceptionRecord>,
}

/// `[perception]` of a manifest: ξ as the perception spec bounds it (eq. 1's sensing term),
/// and the ξ the zones used.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct PerceptionRecord {
    /// The end points' noise bound b = noise_sigma_m · noise_bound_sigmas \[m\].
    pub noise_bound_m: f64,
    /// The oldest a frame in use may be: latency + 1/rate + hold \[s\].
    pub max_age_s: f64,
    /// The human speed the age is covered at: v_h, or the fastest part's under `per-part` [m/s].
    pub speed_mps: f64,
    /// ξ = noise_bound_m + speed_mps · max_age_s \[m\].
    pub xi_derived_m: f64,
    /// The ξ the zones used \[m\] (`supervisor.xi_m`: this derived value or the number given).
    pub xi_used_m: f64,
}

/// `[human_speed]` of a manifest: the human model's fastest capsule point over every instant a
/// run can reach (the motion's period, or the timeout) and whether it is faster than the v_h the
/// supervisor's zones assume.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct HumanSpeedRecord {
    /// Speed of the fastest point \[m/s\].
    pub fastest_point_mps: f64,
    /// When \[s\].
    pub at_s: f64,
    /// The span checked, [0, over_s] \[s\]: the motion's period when a run can see all of it,
    /// else the timeout ([`HumanModel::contract_horizon`]).
    pub over_s: f64,
    /// Which capsule it is a point of.
    pub capsule: String,
    /// `supervisor.human_speed_mps` \[m/s\].
    pub v_h_mps: f64,
    /// Faster than v_h by more than the sampling resolves (0.1 %): `run` and `validate` refuse
    /// such a human unless his file says why (`motion.exceeds_v_h`).
    pub faster_than_v_h: bool,
    /// The human file's reason for exceeding v_h, if it gives one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub exceeds_v_h: Option<String>,
}

/// Where a result came from.
#[derive(Debug, Serialize, PartialEq)]
pub struct Provenance {
    /// Experiment file as given.
    pub experiment_file: String,
    /// Crate version.
    pub crate_version: String,
    /// Git revision of the working tree, when available.
    pub git_revision: String,
    /// Master seed.
    pub seed: u64,
}

impl Provenance {
    /// The provenance of a run of `file` with master seed `seed`, now.
    pub fn of(file: &Path, seed: u64) -> Self {
        Provenance {
            experiment_file: file.display().to_string(),
            crate_version: env!("CARGO_PKG_VERSION").to_string(),
            git_revision: git_revision(),
            seed,
        }
    }
}

impl Plan {
    /// Loads and validates an experiment file without a `[sweep]`, its strategies from the
    /// built-in registry (see [`super::Experiment::load_with`] for any file and registry).
    pub fn load(file: &Path) -> Result<Plan> {
        match super::Experiment::load_with(file, &Registry::builtin())? {
            super::Experiment::Single(plan) => Ok(*plan),
            super::Experiment::Sweep(_) => Err(Error::invalid(
                file,
                "sweep",
                "this call takes one experiment, and the file is a sweep; allowed: a file without [sweep]",
            )),
        }
    }

    /// Validates a parsed experiment (any `[sweep]` in it is ignored), its strategies built from
    /// `registry`. The robot and human come from `robot` and `human` when given (a sweep
    /// point's edited files, whose own errors are returned as the loaders give them), else from
    /// the files the experiment names.
    ///
    /// A human faster than the supervisor's v_h is refused unless his file says why
    /// ([`Self::check_human_contract`]).
    pub fn from_spec(
        file: &Path,
        spec: ExperimentFile,
        robot: Option<RobotFile>,
        human: Option<HumanFile>,
        registry: &Registry,
    ) -> Result<Plan> {
        let plan = Self::from_spec_any_human(file, spec, robot, human, registry)?;
        plan.check_human_contract()?;
        Ok(plan)
    }

    /// [`Self::from_spec`] without the v_h contract (a sweep decides per point whether a human
    /// outside it is refused or skipped).
    pub(super) fn from_spec_any_human(
        file: &Path,
        mut spec: ExperimentFile,
        robot: Option<RobotFile>,
        human: Option<HumanFile>,
        registry: &Registry,
    ) -> Result<Plan> {
        spec.sweep = None;
        let bad = |key: &str, msg: String| Error::invalid(file, key, msg);
        // Each section checks its own values (one idiom, `Validate`); what spans sections after.
        let sections: &[(&str, &dyn Validate)] = &[
            ("experiment", &spec.experiment),
            ("plant", &spec.plant),
            ("controller", &spec.controller),
            ("supervisor", &spec.supervisor),
            ("task", &spec.task),
            ("metrics", &spec.metrics),
            ("robot_safety", &spec.robot_safety),
        ];
        for &(name, section) in sections {
            section.validate().map_err(|p| p.in_section(file, name))?;
        }
        if let Some(perception) = &spec.perception {
            perception.validate().map_err(|p| p.in_section(file, "perception"))?;
        }
        let p = &spec.plant;
        let ratio = spec.supervisor.reaction_time_s / p.dt_s;
        if (ratio - ratio.round()).abs() > 1e-9 * ratio.max(1.0) || ratio.round() < 1.0 {
            return Err(bad(
                "supervisor.reaction_time_s",
                format!(
                    "is {} s, not a whole multiple of plant.dt_s = {} s; allowed: k·dt_s with k = 1, 2, …",
                    spec.supervisor.reaction_time_s, p.dt_s
                ),
            ));
        }
        let t = &spec.task;
        let lists = t.explicit_rad.iter().map(|w| ("task.explicit_rad".to_string(), w));
        let pinned =
            t.pinned.iter().enumerate().map(|(i, p)| (format!("task.pinned[{i}].explicit_rad"), &p.explicit_rad));
        let explicit: Vec<(String, &Vec<Vec<f64>>)> = lists.chain(pinned).collect();
        for (i, p) in t.pinned.iter().enumerate() {
            let sims = spec.experiment.simulations;
            if p.sim >= sims {
                return Err(bad(
                    &format!("task.pinned[{i}].sim"),
                    format!("is {}; allowed: a simulation index below experiment.simulations = {sims}", p.sim),
                ));
            }
            if t.pinned[..i].iter().any(|q| q.sim == p.sim) {
                return Err(bad(
                    &format!("task.pinned[{i}].sim"),
                    format!("pins simulation {} twice; allowed: once", p.sim),
                ));
            }
        }
        if spec.approach.is_empty() {
            return Err(bad(
                "approach",
                format!("is empty; allowed: at least one [[approach]] with a strategy ({})", registry.names()),
            ));
        }
        let mut approaches = Vec::new();
        for (i, a) in spec.approach.iter().enumerate() {
            approaches.push(build_approach(file, i, a, registry)?);
            check_approach_name(file, i, &a.name, &spec.approach[..i])?;
        }
        let (robot_file, human_file) = referenced_files(file, &spec);
        let referenced =
            |key: &str, e: Error| Error::invalid(file, key, format!("names a file that cannot be used: {e}"));
        let robot = match robot {
            Some(r) => RobotModel::from_spec(&robot_file, r)?,
            None => RobotModel::from_file(&robot_file).map_err(|e| referenced("experiment.robot", e))?,
        };
        let human = match (human, spec.experiment.cell_drawn_for_reach_m) {
            (Some(h), None) => HumanModel::from_spec(&human_file, h)?,
            (None, None) => HumanModel::from_file(&human_file).map_err(|e| referenced("experiment.human", e))?,
            (h, Some(drawn_for)) => {
                let h = match h {
                    Some(h) => h,
                    None => crate::error::read_toml(&human_file).map_err(|e| referenced("experiment.human", e))?,
                };
                let key = "experiment.cell_drawn_for_reach_m";
                let scaled = HumanModel::scale_cell(file, key, h, robot.reach / drawn_for)?;
                HumanModel::from_spec(&human_file, scaled)
                    .map_err(|e| bad(key, format!("scales the human's cell to an unusable one: {e}")))?
            }
        };
        // The gains, one per joint of this robot (the manifest records them).
        let controller = spec.controller.resolved(robot.dof()).map_err(|p| p.in_section(file, "controller"))?;
        // The paper's task rule moves one joint to its velocity limit per segment; if that
        // joint's displacement exceeds its range the rule never finds a waypoint with it as
        // the limiting joint, and the random search fails far into a batch.
        let random_tasks = t.explicit_rad.is_none() && t.pinned.len() < spec.experiment.simulations;
        if random_tasks {
            crate::trajectory::task::check_task_rule(&robot, t)
                .map_err(|m| bad("task.segment_time_s", format!("{m} ({})", robot_file.display())))?;
        }
        let mut rnea = crate::robot::RneaData::default();
        for (key, w) in &explicit {
            for (i, q) in w.iter().enumerate() {
                if q.len() != robot.dof() {
                    return Err(bad(
                        &format!("{key}[{i}]"),
                        format!(
                            "has {} angles; allowed: one per joint of {} ({})",
                            q.len(),
                            robot_file.display(),
                            robot.dof()
                        ),
                    ));
                }
                if !robot.within_position_limits(&RobotModel::joint_vec(q)) {
                    return Err(bad(
                        &format!("{key}[{i}]"),
                        format!("{q:?} lies outside the joint limits of {}", robot_file.display()),
                    ));
                }
            }
            // A given task is checked as a random one is (torque, self-collision and table at the
            // check samples; and the velocity limits), unless the file opts out.
            if !t.check_explicit {
                continue;
            }
            for (i, pair) in w.windows(2).enumerate() {
                let (q0, q1) = (RobotModel::joint_vec(&pair[0]), RobotModel::joint_vec(&pair[1]));
                let n = t.check_samples;
                if let Some((k, why)) =
                    crate::trajectory::task::segment_problem(&robot, &mut rnea, &q0, &q1, t.segment_time_s, n)
                {
                    return Err(bad(
                        key,
                        format!(
                            "segment {i} (configurations {i} -> {}) fails at check sample {k} of {n} (t = {:.3} s into \
                             it): {why} ({}); allowed: segments a random task would accept, or [task] \
                             check_explicit = false to run it unchecked",
                            i + 1,
                            t.segment_time_s * k as f64 / (n - 1) as f64,
                            robot_file.display()
                        ),
                    ));
                }
            }
        }
        if let (Some(perception), crate::safety::Xi::Margin(xi)) = (&spec.perception, spec.supervisor.xi_m) {
            let derived = perception.xi_m(spec.supervisor.fastest_human_speed());
            if xi < derived * (1.0 - 1e-12) && perception.xi_below_derived.is_none() {
                return Err(bad(
                    "supervisor.xi_m",
                    format!(
                        "is {xi} m, below the {derived:.4} m that [perception] needs (xi = noise bound + speed x \
                         (latency + 1/rate + hold) = {:.4} m + {} m/s x {:.4} s): the zones would not cover where \
                         the human can be while the frame in use ages; allowed: xi_m = \"from-perception\", a \
                         number of at least {derived:.4}, or [perception] xi_below_derived = \"why it may be \
                         smaller\"",
                        perception.noise_bound_m(),
                        spec.supervisor.fastest_human_speed(),
                        perception.max_age_s()
                    ),
                ));
            }
        }
        let horizon = human.contract_horizon(spec.experiment.timeout_s);
        let human_speed = human_speed_record_for(&human, &spec.supervisor, horizon);
        let pfl_file = spec.pfl.regions.as_ref().map(|r| file.parent().unwrap_or(Path::new(".")).join(r));
        let pfl = match &pfl_file {
            Some(path) => crate::safety::pfl::PflLimits::from_file(path).map_err(|e| referenced("pfl.regions", e))?,
            None => crate::safety::pfl::PflLimits::default(),
        };
        Ok(Plan {
            file: file.to_path_buf(),
            spec,
            robot,
            human,
            robot_file,
            human_file,
            approaches,
            controller,
            point: None,
            human_speed,
            pfl,
            pfl_file,
        })
    }

    /// The v_h contract: the human's fastest capsule point over every instant a run can reach
    /// (his motion's period, or the timeout) is no faster than the supervisor's v_h (eq. 4;
    /// within the 0.1 % the sampling resolves), or his file says why (`motion.exceeds_v_h`). The
    /// error names both files, both keys, the speed, the capsule and when.
    pub fn check_human_contract(&self) -> Result<()> {
        let r = &self.human_speed;
        if !r.faster_than_v_h || r.exceeds_v_h.is_some() {
            return Ok(());
        }
        Err(Error::invalid(
            &self.human_file,
            "motion.exceeds_v_h",
            format!(
                "is not given, and the human moves a point of his {} capsule at {:.3} m/s (t = {:.3} s, of the {:.3} s \
                 a run can see), \
                 faster than the v_h the zones assume (supervisor.human_speed_mps = {} m/s in {}); allowed: a human \
                 within v_h (a `within-speed` turn keeps the body's turns within speed_mps: [motion] turn = \
                 \"within-speed\"), supervisor.human_speed_mps of at least {:.3}, or [motion] exceeds_v_h = \"why he \
                 may\" in the human file",
                r.capsule,
                r.fastest_point_mps,
                r.at_s,
                r.over_s,
                r.v_h_mps,
                self.file.display(),
                r.fastest_point_mps
            ),
        ))
    }

    /// Adds an approach after the file's, as one more `[[approach]]` of the file would be: it is
    /// validated the same way, recorded in the manifest, runs on the same tasks and is paired
    /// with the others in the reports. Its strategy is resolved in `registry`.
    pub fn add_approach(&mut self, approach: ApproachSpec, registry: &Registry) -> Result<()> {
        let i = self.spec.approach.len();
        check_approach_name(&self.file, i, &approach.name, &self.spec.approach)?;
        self.approaches.push(build_approach(&self.file, i, &approach, registry)?);
        self.spec.approach.push(approach);
        Ok(())
    }

    /// The human's fastest capsule point over a run, (speed \[m/s\], t \[s\]), when it is
    /// faster than the supervisor's v_h (`supervisor.human_speed_mps`, eq. 3) by more than the
    /// 1 ms sampling resolves (0.1 %) and his file says why (a plan with such a human and no
    /// reason is refused): the zones then do not bound where the human can be within t_r + t_s,
    /// and a run can touch while the robot moves.
    pub fn human_faster_than_assumed(&self) -> Option<(f64, f64)> {
        let r = &self.human_speed;
        r.faster_than_v_h.then_some((r.fastest_point_mps, r.at_s))
    }

    /// The warning for the human's fastest point (speed \[m/s\], t \[s\]) that
    /// [`Self::human_faster_than_assumed`] found, naming both files, the keys, the two
    /// speeds and the human file's reason; `scope` says which plans it holds for (a sweep's
    /// points).
    pub fn speed_warning_text(&self, scope: &str, (fastest, at): (f64, f64)) -> String {
        let walking = match &self.human.spec.motion {
            crate::human::model::spec::Motion::Path { speed_mps, clip: None, .. } => {
                format!("motion.speed_mps = {speed_mps} m/s, its [pose]")
            }
            crate::human::model::spec::Motion::Path { speed_mps, clip: Some(c), .. } => {
                format!("motion.speed_mps = {speed_mps} m/s, the limbs of the recorded clip {}", c.file)
            }
            crate::human::model::spec::Motion::Stationary { .. } => "standing, its [pose]".to_string(),
            crate::human::model::spec::Motion::Recorded { file, .. } => format!("the recorded clip {file}"),
        };
        let bound = match self.spec.supervisor.human_speed_model {
            crate::safety::HumanSpeedModel::Uniform => {
                format!(
                    "v_h in {}: supervisor.human_speed_mps = {} m/s",
                    self.file.display(),
                    self.spec.supervisor.human_speed_mps
                )
            }
            crate::safety::HumanSpeedModel::PerPart => format!(
                "bound of its part in {} (supervisor.human_part_speeds_mps: {} m/s)",
                self.file.display(),
                self.human_speed.v_h_mps
            ),
        };
        format!(
            "{scope}the human of {} ({walking}) moves a point of his {} capsule at {fastest:.2} m/s (t = {at:.3} s), \
             faster than the {bound}; the zones do not cover how far he can move within t_r + t_s (his file: \
             exceeds_v_h = {:?})",
            self.human_file.display(),
            self.human_speed.capsule,
            self.human_speed.exceeds_v_h.as_deref().unwrap_or("")
        )
    }

    /// Nominal simulated time of one run (the task's segments, no stops) \[s\].
    pub fn nominal_run_s(&self) -> f64 {
        let t = &self.spec.task;
        let segments = t.explicit_rad.as_ref().map_or(t.waypoints, |w| w.len() - 1);
        segments as f64 * t.segment_time_s
    }

    /// The per-run setup shared by all runs.
    pub fn setup(&self) -> EpisodeSetup<'_> {
        EpisodeSetup {
            robot: &self.robot,
            human: &self.human,
            plant: self.spec.plant,
            controller: &self.controller,
            supervisor: self.supervisor(),
            timeout_s: self.spec.experiment.timeout_s,
            robot_safety: self.spec.robot_safety,
            arrival_tolerance_rad: self.spec.metrics.arrival_tolerance_rad,
            perception: self.spec.perception.as_ref(),
            perception_seed: 0,
        }
    }

    /// The supervisor's parameters as run: `xi_m = "from-perception"` replaced by the value
    /// [`Self::perception_record`] derives.
    pub fn supervisor(&self) -> crate::safety::SupervisorParams {
        let mut p = self.spec.supervisor;
        p.pfl = self.pfl;
        if p.xi_m == crate::safety::Xi::FromPerception {
            p.xi_m = crate::safety::Xi::Margin(self.derived_xi_m());
        }
        p
    }

    /// ξ as `[perception]` bounds it (0 without one: a human seen exactly).
    fn derived_xi_m(&self) -> f64 {
        let speed = self.spec.supervisor.fastest_human_speed();
        self.spec.perception.as_ref().map_or(0.0, |p| p.xi_m(speed))
    }

    /// The manifest's `[perception]`: with a `[perception]` section or ξ derived from it.
    pub fn perception_record(&self) -> Option<PerceptionRecord> {
        let derived = self.spec.supervisor.xi_m == crate::safety::Xi::FromPerception;
        if self.spec.perception.is_none() && !derived {
            return None;
        }
        let speed = self.spec.supervisor.fastest_human_speed();
        let (noise_bound_m, max_age_s) =
            self.spec.perception.as_ref().map_or((0.0, 0.0), |p| (p.noise_bound_m(), p.max_age_s()));
        Some(PerceptionRecord {
            noise_bound_m,
            max_age_s,
            speed_mps: speed,
            xi_derived_m: self.derived_xi_m(),
            xi_used_m: self.supervisor().xi(),
        })
    }

    /// The manifest text (TOML) of this plan.
    pub fn manifest(&self) -> String {
        let mut resolved = self.spec.clone();
        resolved.experiment.robot = self.robot_file.display().to_string();
        resolved.experiment.human = self.human_file.display().to_string();
        if let Some(f) = &self.pfl_file {
            resolved.pfl.regions = Some(f.display().to_string());
        }
        resolved.controller = self.controller.clone();
        let robot = self.robot.manifest_spec();
        let manifest = Manifest {
            provenance: Provenance::of(&self.file, self.spec.experiment.seed),
            point: self.point.as_ref(),
            experiment: &resolved,
            robot: &robot,
            human: &self.human.spec,
            others: self.human.others.iter().map(|o| &o.spec).collect(),
            human_speed: self.human_speed.clone(),
            perception: self.perception_record(),
        };
        toml::to_string(&manifest).expect("the manifest serialises")
    }
}

/// The fastest capsule point of the cell's people over [0, `horizon_s`] against one bound,
/// `v_h` \[m/s\], for every part.
pub fn human_speed_record(human: &HumanModel, v_h: f64, horizon_s: f64) -> HumanSpeedRecord {
    speed_record(human, &[v_h; crate::human::N_HUMAN_CAPSULES], horizon_s)
}

/// [`human_speed_record`] under the supervisor's speed model (per-part: each capsule against its
/// own part's bound).
pub fn human_speed_record_for(
    human: &HumanModel,
    p: &crate::safety::SupervisorParams,
    horizon_s: f64,
) -> HumanSpeedRecord {
    speed_record(human, &std::array::from_fn(|k| p.part_speed(k)), horizon_s)
}

/// The capsule whose fastest point over [0, `horizon_s`] comes closest to (or goes furthest
/// beyond) its part's bound in `bounds` — but, when a person who declares nothing moves a point
/// beyond its bound, his worst capsule: one person's declaration (`motion.exceeds_v_h`) never
/// covers another's.
fn speed_record(
    human: &HumanModel,
    bounds: &[f64; crate::human::N_HUMAN_CAPSULES],
    horizon_s: f64,
) -> HumanSpeedRecord {
    use crate::human::pose::part_of;
    let people: Vec<&HumanModel> = human.people().collect();
    let peaks = human.capsule_peaks_over(horizon_s);
    let ratio = |k: usize| peaks[k].0 / bounds[part_of(k)];
    let beyond = |k: usize| peaks[k].0 > bounds[part_of(k)] * (1.0 + HUMAN_SPEED_RESOLUTION);
    let declared = |k: usize| people[k / crate::human::N_HUMAN_CAPSULES].exceeds_v_h.is_some();
    let worst = |keep: &dyn Fn(usize) -> bool| {
        (0..peaks.len()).filter(|&k| keep(k)).fold(None, |best: Option<usize>, k| match best {
            Some(b) if ratio(b) >= ratio(k) => Some(b),
            _ => Some(k),
        })
    };
    let (k, exceeds_v_h) = match worst(&|k| beyond(k) && !declared(k)) {
        Some(k) => (k, None),
        None => (worst(&|_| true).expect("a person has capsules"), human.exceeds_v_h_reasons()),
    };
    HumanSpeedRecord {
        fastest_point_mps: peaks[k].0,
        at_s: peaks[k].1,
        over_s: horizon_s,
        capsule: human.capsule_name(k),
        v_h_mps: bounds[part_of(k)],
        faster_than_v_h: beyond(k),
        exceeds_v_h,
    }
}

/// The robot and human files an experiment names, resolved against the experiment file's folder.
pub fn referenced_files(file: &Path, spec: &ExperimentFile) -> (PathBuf, PathBuf) {
    let base = file.parent().unwrap_or(Path::new("."));
    (base.join(&spec.experiment.robot), base.join(&spec.experiment.human))
}

/// An approach's name is non-empty, holds no comma, quote or newline (it is a CSV cell) and is
/// not used by an earlier one.
fn check_approach_name(file: &Path, i: usize, name: &str, earlier: &[ApproachSpec]) -> Result<()> {
    let key = format!("approach[{i}].name");
    if earlier.iter().any(|b| b.name == name) {
        return Err(Error::invalid(file, key, format!("{name:?} is used twice; allowed: unique names")));
    }
    if name.is_empty() || name.contains([',', '"', '\n']) {
        return Err(Error::invalid(
            file,
            key,
            format!("is {name:?}, allowed: a non-empty name without commas or quotes"),
        ));
    }
    Ok(())
}

fn build_approach(file: &Path, i: usize, a: &ApproachSpec, registry: &Registry) -> Result<Approach> {
    if !registry.knows(&a.strategy) {
        return Err(Error::invalid(
            file,
            format!("approach[{i}].strategy"),
            format!("unknown strategy {:?}; known: {}", a.strategy, registry.names()),
        ));
    }
    let strategy =
        registry.build(&a.strategy, &a.params).map_err(|m| Error::invalid(file, format!("approach[{i}].params"), m))?;
    Ok(Approach { name: a.name.clone(), strategy_name: a.strategy.clone(), strategy })
}

/// `git rev-parse HEAD` of the current folder, or "unknown".
fn git_revision() -> String {
    std::process::Command::new("git")
        .args(["rev-parse", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into())
}
