//! Supervisor parameters (SPEC §8), from the experiment TOML, validated.

use serde::{Deserialize, Serialize};

/// How the stop distance S_s accounts for the direction towards the human.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DeltaMode {
    /// δ(t) re-evaluated per capsule along the stop, the human moved towards the robot (Fig. 3).
    PerCapsule,
    /// δ fixed at the start of the stop (the paper's experimental simplification, Sect. 5).
    Constant,
}

/// Which stop is engaged when a tick finds danger.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StopEngagement {
    /// The stop the previous tick certified (it starts now, at t0): the check at t0 − t_r
    /// proved it safe, so the guarantee survives the one-period detection latency.
    CertifiedBackup,
    /// The stop planned at this tick, engaged at t0 + t_r (the paper's wording). Between the
    /// last safe tick and the start of braking 2 t_r pass while the zones cover one.
    AfterReaction,
}

/// When a stopped robot is released (the start counts as a release from rest).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RestartRule {
    /// As soon as the zones of the restart, evaluated at rest now, are clear of the human
    /// (a receding horizon of one tick: at rest the zones are r_v + v_h (t_r + t_s)).
    Receding,
    /// Only when, at `restart_samples` instants over `restart_horizon_s` of the restart, the
    /// strategy's zones around the robot at its pose then stay clear of the human moved
    /// towards it at v_h meanwhile.
    Lookahead,
    /// Once the zones of the restart, evaluated at rest at every tick, have stayed clear of the
    /// human as he is for `restart_hold_s` (a restart delay after the protective field clears;
    /// the time before t = 0 counts as clear, so an unobstructed start is not delayed).
    Hold,
}

impl RestartRule {
    /// The name used in experiment files.
    pub fn name(self) -> &'static str {
        match self {
            RestartRule::Receding => "receding",
            RestartRule::Lookahead => "lookahead",
            RestartRule::Hold => "hold",
        }
    }
}

/// The stop a searching strategy engages when no stop of its own meets eq. (7) within
/// [t_s,min, t_s,wc].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Fallback {
    /// The strategy's own stop at t_s,wc (the paper's), feasible or not.
    #[default]
    WorstCase,
    /// The free-final glide ([`StopFamily::Glide`]) at its shortest feasible time within
    /// [t_s,min, t_s,wc]; the worst case if none is.
    ///
    /// [`StopFamily::Glide`]: crate::safety::stop::StopFamily::Glide
    Glide,
    /// The brake along the current velocity ([`StopFamily::Brake`]) at its shortest feasible
    /// time within [t_s,min, t_s,wc]; the worst case if none is.
    ///
    /// [`StopFamily::Brake`]: crate::safety::stop::StopFamily::Brake
    Brake,
}

/// `[supervisor]` of an experiment (keys left out take the defaults of SPEC §8).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SupervisorParams {
    /// Reaction time t_r = supervisor period \[s\]; a whole multiple of the plant step.
    pub reaction_time_s: f64,
    /// Human speed v_h assumed by the supervisor [m/s] (eq. 4).
    pub human_speed_mps: f64,
    /// Shortest stop time considered, t_s,min \[s\].
    pub stop_time_min_s: f64,
    /// Worst-case stop time t_s,wc \[s\] (fallback when no stop is feasible).
    pub stop_time_worst_case_s: f64,
    /// Extra margin ξ of eq. (1) \[m\].
    pub xi_m: f64,
    /// Direction handling of directed strategies.
    pub delta: DeltaMode,
    /// Samples (including both ends) at which a candidate stop is checked against the torque
    /// and joint limits.
    pub feasibility_samples: usize,
    /// Samples (including both ends) of the stop for the integral S_s (eq. 3).
    pub zone_samples: usize,
    /// Fraction of tau_max a planned stop must leave unused: headroom for the tracking
    /// controller's feedback and for torque peaks between feasibility samples.
    pub torque_margin: f64,
    /// Which stop a detected danger engages.
    pub engagement: StopEngagement,
    /// When a stopped robot is released.
    pub restart: RestartRule,
    /// How far ahead `lookahead` checks the restart \[s\].
    pub restart_horizon_s: f64,
    /// Instants (both ends included) at which `lookahead` checks the restart.
    pub restart_samples: usize,
    /// Shortest restart trajectory \[s\] (a robot stopped at its waypoint needs no motion).
    pub restart_min_s: f64,
    /// `hold`: how long the restart's zones must have stayed clear before it is released \[s\].
    pub restart_hold_s: f64,
    /// Time the robot rests after a stop before any release check, under every rule \[s\].
    pub restart_dwell_s: f64,
    /// The stop engaged when a searching strategy finds none feasible.
    pub fallback: Fallback,
    /// Largest |dκ/dt| of a commanded path speed κ \[1/s\] (speed-scaling strategies and the
    /// restart from a path stop): 10 takes κ from 1 to 0 in 0.1 s.
    pub speed_rate_max_per_s: f64,
}

impl Default for SupervisorParams {
    fn default() -> Self {
        SupervisorParams {
            reaction_time_s: 0.005,
            human_speed_mps: 1.6,
            stop_time_min_s: 0.01,
            stop_time_worst_case_s: 0.4,
            xi_m: 0.0,
            delta: DeltaMode::PerCapsule,
            feasibility_samples: 20,
            zone_samples: 10,
            torque_margin: 0.05,
            engagement: StopEngagement::CertifiedBackup,
            restart: RestartRule::Receding,
            restart_horizon_s: 0.5,
            restart_samples: 10,
            restart_min_s: 0.01,
            restart_hold_s: 0.0,
            restart_dwell_s: 0.0,
            fallback: Fallback::WorstCase,
            speed_rate_max_per_s: 10.0,
        }
    }
}

impl crate::error::Validate for SupervisorParams {
    fn validate(&self) -> Result<(), crate::error::Problem> {
        use crate::error::{check, Problem};
        // Bounds far beyond any robot cell, so that a typo (1e300) is refused rather than run.
        check::positive_at_most("reaction_time_s", self.reaction_time_s, 1.0, "s")?;
        check::positive_at_most("human_speed_mps", self.human_speed_mps, 100.0, "m/s")?;
        check::positive_at_most("stop_time_min_s", self.stop_time_min_s, 10.0, "s")?;
        check::positive_at_most("stop_time_worst_case_s", self.stop_time_worst_case_s, 10.0, "s")?;
        if self.stop_time_min_s >= self.stop_time_worst_case_s {
            return Err(Problem::new(
                "stop_time_min_s",
                format!(
                    "is {} but stop_time_worst_case_s is {}; allowed: stop_time_min_s < stop_time_worst_case_s",
                    self.stop_time_min_s, self.stop_time_worst_case_s
                ),
            ));
        }
        check::nonnegative_at_most("xi_m", self.xi_m, 100.0, "m")?;
        check::fraction_below("torque_margin", self.torque_margin, 0.5)?;
        check::positive_at_most("restart_horizon_s", self.restart_horizon_s, 60.0, "s")?;
        check::positive_at_most("speed_rate_max_per_s", self.speed_rate_max_per_s, 1e6, "1/s")?;
        check::nonnegative_at_most("restart_hold_s", self.restart_hold_s, 3600.0, "s")?;
        check::nonnegative_at_most("restart_dwell_s", self.restart_dwell_s, 3600.0, "s")?;
        check::positive_at_most("restart_min_s", self.restart_min_s, 60.0, "s")?;
        // With two samples a stop is checked only where it starts and where it rests, so every
        // t_s would pass: at least one sample inside it.
        check::within("feasibility_samples", self.feasibility_samples, 3, 10_000)?;
        check::within("zone_samples", self.zone_samples, 2, 10_000)?;
        check::within("restart_samples", self.restart_samples, 2, 10_000)?;
        Ok(())
    }
}
