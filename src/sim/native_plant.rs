//! Our own forward dynamics with a fixed-step integrator: the cross-check of the rapier plant.

use crate::math::JointVec;
use crate::robot::{bias_torque, crba, friction_torque, CrbaData, RneaData, RobotModel};

use super::plant::{Plant, PlantEffects};

/// Fixed-step integrators of the native plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integrator {
    /// dq += dt·ddq(q, dq); q += dt·dq (new velocity): symplectic, like rapier's.
    SemiImplicitEuler,
    /// Classical fourth-order Runge–Kutta on (q, dq).
    Rk4,
}

/// Forward dynamics `ddq = M(q)⁻¹ (tau − C(q,dq) dq − g(q) − tau_f(dq))`, integrated in-house.
pub struct NativePlant {
    model: RobotModel,
    dt: f64,
    substeps: u32,
    integrator: Integrator,
    effects: PlantEffects,
    q: JointVec,
    dq: JointVec,
    rnea: RneaData,
    crba: CrbaData,
}

impl NativePlant {
    /// A plant of `model` with step `dt` \[s\] split into `substeps` integrator steps.
    pub fn new(model: &RobotModel, dt: f64, substeps: u32, integrator: Integrator, effects: PlantEffects) -> Self {
        let mut model = model.clone();
        if !effects.gravity {
            model.gravity = 0.0;
        }
        NativePlant {
            model,
            dt,
            substeps: substeps.max(1),
            integrator,
            effects,
            q: JointVec::zeros(),
            dq: JointVec::zeros(),
            rnea: RneaData::default(),
            crba: CrbaData::default(),
        }
    }

    /// Joint accelerations [rad/s²] under commanded torques `tau_cmd` at (q, dq).
    pub fn acceleration(&mut self, q: &JointVec, dq: &JointVec, tau_cmd: &JointVec) -> JointVec {
        let mut rhs = tau_cmd - bias_torque(&self.model, &mut self.rnea, q, dq);
        if self.effects.friction {
            rhs -= friction_torque(&self.model, dq);
        }
        let m = *crba(&self.model, &mut self.crba, q);
        m.cholesky().expect("the mass matrix of a validated model is positive definite").solve(&rhs)
    }
}

impl Plant for NativePlant {
    fn name(&self) -> &'static str {
        match self.integrator {
            Integrator::SemiImplicitEuler => "native-euler",
            Integrator::Rk4 => "native-rk4",
        }
    }

    fn dt(&self) -> f64 {
        self.dt
    }

    fn reset(&mut self, q: &JointVec, dq: &JointVec) {
        self.q = *q;
        self.dq = *dq;
    }

    fn step(&mut self, tau_cmd: &JointVec) {
        let h = self.dt / self.substeps as f64;
        for _ in 0..self.substeps {
            let (q, dq) = (self.q, self.dq);
            match self.integrator {
                Integrator::SemiImplicitEuler => {
                    self.dq = dq + self.acceleration(&q, &dq, tau_cmd) * h;
                    self.q = q + self.dq * h;
                }
                Integrator::Rk4 => {
                    let k1v = self.acceleration(&q, &dq, tau_cmd);
                    let k1q = dq;
                    let (q2, dq2) = (q + k1q * (h / 2.0), dq + k1v * (h / 2.0));
                    let k2v = self.acceleration(&q2, &dq2, tau_cmd);
                    let (q3, dq3) = (q + dq2 * (h / 2.0), dq + k2v * (h / 2.0));
                    let k3v = self.acceleration(&q3, &dq3, tau_cmd);
                    let (q4, dq4) = (q + dq3 * h, dq + k3v * h);
                    let k4v = self.acceleration(&q4, &dq4, tau_cmd);
                    self.q = q + (k1q + dq2 * 2.0 + dq3 * 2.0 + dq4) * (h / 6.0);
                    self.dq = dq + (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (h / 6.0);
                }
            }
        }
    }

    fn state(&self) -> (JointVec, JointVec) {
        (self.q, self.dq)
    }
}
