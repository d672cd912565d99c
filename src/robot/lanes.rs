//! [`rnea`](super::rnea()) for several states at once. Each lane runs the scalar routine's
//! floating-point operations in the same order with the same operands (IEEE products and sums
//! commute, so only the grouping matters, and it is nalgebra's), so its torques are those of a
//! scalar call to the bit (tested below); the lanes only share the instructions, laid out so
//! that the compiler can keep them in SIMD registers. The feasibility check of a stop evaluates
//! its samples this way (`safety::stop::check_stop`).

use std::ops::{Add, Mul, Sub};

use super::friction::friction_torque;
use super::model::RobotModel;
use super::rnea::Terms;
use crate::math::{JointVec, Mat3, Vec3, MAX_JOINTS};

/// States evaluated together.
pub const LANES: usize = 4;

/// One scalar per lane.
#[derive(Debug, Clone, Copy)]
struct X([f64; LANES]);

impl X {
    #[inline(always)]
    fn splat(v: f64) -> Self {
        X([v; LANES])
    }
}

/// `impl $op for X`: the operation lane by lane.
macro_rules! lane_op {
    ($op:ident, $method:ident, $assign:tt) => {
        impl $op for X {
            type Output = X;
            #[inline(always)]
            fn $method(mut self, o: X) -> X {
                for (x, o) in self.0.iter_mut().zip(o.0) {
                    *x $assign o;
                }
                self
            }
        }
    };
}

lane_op!(Add, add, +=);
lane_op!(Sub, sub, -=);
lane_op!(Mul, mul, *=);

impl Mul<f64> for X {
    type Output = X;
    #[inline(always)]
    fn mul(mut self, o: f64) -> X {
        for x in &mut self.0 {
            *x *= o;
        }
        self
    }
}

/// A 3-vector per lane.
#[derive(Debug, Clone, Copy)]
struct V([X; 3]);

impl V {
    /// nalgebra's `a.cross(b)`: (a_y b_z − a_z b_y, a_z b_x − a_x b_z, a_x b_y − a_y b_x).
    #[inline(always)]
    fn cross(&self, b: &V) -> V {
        let ([ax, ay, az], [bx, by, bz]) = (self.0, b.0);
        V([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx])
    }

    /// `self.cross(c)` for a `c` shared by the lanes.
    #[inline(always)]
    fn cross_const(&self, c: &Vec3) -> V {
        let [ax, ay, az] = self.0;
        V([ay * c.z - az * c.y, az * c.x - ax * c.z, ax * c.y - ay * c.x])
    }

    /// `c.cross(self)` for a `c` shared by the lanes.
    #[inline(always)]
    fn const_cross(c: &Vec3, b: &V) -> V {
        let [bx, by, bz] = b.0;
        V([bz * c.y - by * c.z, bx * c.z - bz * c.x, by * c.x - bx * c.y])
    }

    /// `self * s` for a scalar shared by the lanes.
    #[inline(always)]
    fn scale(&self, s: f64) -> V {
        let [x, y, z] = self.0;
        V([x * s, y * s, z * s])
    }

    /// `Vec3::z() * s`, entry by entry as nalgebra forms it: (0·s, 0·s, 1·s).
    #[inline(always)]
    fn z_times(s: X) -> V {
        V([s * 0.0, s * 0.0, s * 1.0])
    }
}

impl Add for V {
    type Output = V;
    #[inline(always)]
    fn add(self, o: V) -> V {
        V([self.0[0] + o.0[0], self.0[1] + o.0[1], self.0[2] + o.0[2]])
    }
}

/// `m * v` for a matrix shared by the lanes, grouped as nalgebra's product:
/// (m_r0 v_x + m_r1 v_y) + m_r2 v_z.
#[inline(always)]
fn const_mul(m: &Mat3, v: &V) -> V {
    let [x, y, z] = v.0;
    let row = |r: usize| x * m[(r, 0)] + y * m[(r, 1)] + z * m[(r, 2)];
    V([row(0), row(1), row(2)])
}

/// A joint's rotation R_{i−1,i} = rot_alpha · Rz(θ) per lane: its first two columns vary, the
/// third is rot_alpha's.
#[derive(Debug, Clone, Copy)]
struct Rot {
    c0: V,
    c1: V,
    c2: Vec3,
}

impl Rot {
    /// [`mul_rot_z`](crate::math::mul_rot_z) per lane: (m₀ c + m₁ s, m₀ (−s) + m₁ c, m₂).
    #[inline(always)]
    fn new(m: &Mat3, sin: X, cos: X) -> Rot {
        let mut neg_sin = sin;
        for s in &mut neg_sin.0 {
            *s = -*s;
        }
        let c0 = |r: usize| cos * m[(r, 0)] + sin * m[(r, 1)];
        let c1 = |r: usize| neg_sin * m[(r, 0)] + cos * m[(r, 1)];
        Rot { c0: V([c0(0), c0(1), c0(2)]), c1: V([c1(0), c1(1), c1(2)]), c2: m.column(2).into_owned() }
    }

    /// `R * v`: (R_r0 v_x + R_r1 v_y) + R_r2 v_z.
    #[inline(always)]
    fn mul(&self, v: &V) -> V {
        let [x, y, z] = v.0;
        let row = |r: usize| self.c0.0[r] * x + self.c1.0[r] * y + z * self.c2[r];
        V([row(0), row(1), row(2)])
    }

    /// `R.transpose() * v`: row r of Rᵀ is column r of R, so (R_0r v_x + R_1r v_y) + R_2r v_z.
    #[inline(always)]
    fn tr_mul(&self, v: &V) -> V {
        let [x, y, z] = v.0;
        let dot = |c: &V| c.0[0] * x + c.0[1] * y + c.0[2] * z;
        V([dot(&self.c0), dot(&self.c1), x * self.c2[0] + y * self.c2[1] + z * self.c2[2]])
    }
}

/// The states of one call: `LANES` references to each of q, dq and ddq.
pub type States<'a> = [&'a JointVec; LANES];

/// [`rnea`](super::rnea()) at `LANES` states: `tau[l]` becomes `rnea(model, _, q[l], dq[l], ddq[l],
/// terms)` to the bit. Allocation-free.
pub fn rnea_lanes(
    model: &RobotModel,
    q: States<'_>,
    dq: States<'_>,
    ddq: States<'_>,
    terms: Terms,
    tau: &mut [JointVec; LANES],
) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, the only requirement of the function.
        return unsafe { rnea_lanes_avx2(model, q, dq, ddq, terms, tau) };
    }
    rnea_lanes_impl(model, q, dq, ddq, terms, tau)
}

/// [`rnea_lanes_impl`] compiled for AVX2, where the four lanes fit one register. The
/// instructions change, not the operations: AVX2 has no fused multiply-add, and nothing lets
/// the compiler contract a product and a sum into one, so each result is rounded as before.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn rnea_lanes_avx2(
    model: &RobotModel,
    q: States<'_>,
    dq: States<'_>,
    ddq: States<'_>,
    terms: Terms,
    tau: &mut [JointVec; LANES],
) {
    rnea_lanes_impl(model, q, dq, ddq, terms, tau)
}

#[inline(always)]
fn rnea_lanes_impl(
    model: &RobotModel,
    q: States<'_>,
    dq: States<'_>,
    ddq: States<'_>,
    terms: Terms,
    tau: &mut [JointVec; LANES],
) {
    let zero = X::splat(0.0);
    let lane = |v: &States<'_>, i: usize| {
        let mut x = zero;
        for (x, v) in x.0.iter_mut().zip(v) {
            *x = v[i];
        }
        x
    };
    let mut omega = V([zero; 3]);
    let mut domega = V([zero; 3]);
    let mut dv = if terms.gravity { V([zero, zero, X::splat(model.gravity)]) } else { V([zero; 3]) };
    // Forward pass, with each link's force and moment about its frame origin as the scalar
    // routine's second pass computes them: (rotation, force, moment) per joint.
    let nothing = V([zero; 3]);
    let mut links = [(Rot { c0: nothing, c1: nothing, c2: Vec3::zeros() }, nothing, nothing); MAX_JOINTS];
    for (i, link) in links.iter_mut().enumerate() {
        let j = &model.joints[i];
        let (mut sin, mut cos) = (zero, zero);
        for ((s, c), q) in sin.0.iter_mut().zip(&mut cos.0).zip(&q) {
            (*s, *c) = (q[i] + j.theta_offset).sin_cos();
        }
        let r = Rot::new(&j.rot_alpha, sin, cos);
        let p = &j.origin;
        let dv_next = r.tr_mul(&(domega.cross_const(p) + omega.cross(&omega.cross_const(p)) + dv));
        let omega_parent = r.tr_mul(&omega);
        let z_dq = V::z_times(lane(&dq, i));
        let omega_next = omega_parent + z_dq;
        let domega_next = r.tr_mul(&domega) + omega_parent.cross(&z_dq) + V::z_times(lane(&ddq, i));
        let l = &model.links[i];
        let (w, dw, a) = (&omega_next, &domega_next, &dv_next);
        let h = &l.first_moment;
        let force = a.scale(l.mass) + dw.cross_const(h) + w.cross(&w.cross_const(h));
        let moment =
            const_mul(&l.inertia_origin, dw) + w.cross(&const_mul(&l.inertia_origin, w)) + V::const_cross(h, a);
        omega = omega_next;
        domega = domega_next;
        dv = dv_next;
        *link = (r, force, moment);
    }
    let mut f = V([zero; 3]);
    let mut n = V([zero; 3]);
    for i in (0..MAX_JOINTS).rev() {
        if i + 1 < MAX_JOINTS {
            let rot_child = &links[i + 1].0;
            let f_child = rot_child.mul(&f);
            n = rot_child.mul(&n) + V::const_cross(&model.joints[i + 1].origin, &f_child);
            f = f_child;
        }
        f = f + links[i].1;
        n = n + links[i].2;
        for (l, t) in tau.iter_mut().enumerate() {
            t[i] = n.0[2].0[l];
        }
    }
    if terms.friction {
        for (t, dq) in tau.iter_mut().zip(dq) {
            *t += friction_torque(model, dq);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;
    use crate::robot::{rnea, RneaData};

    fn refs(v: &[JointVec; LANES]) -> States<'_> {
        std::array::from_fn(|l| &v[l])
    }

    /// Every lane's torques equal a scalar RNEA call's to the bit (a zero's sign aside), for
    /// every combination of terms, on random states from rest to well beyond the limits; the
    /// AVX2 build and the portable one agree to the bit.
    #[test]
    fn every_lane_is_the_scalar_rnea_to_the_bit() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("robots");
        every_lane_is_the_scalar_rnea_on(&RobotModel::panda());
        // Robots of 6 and 7 joints read from URDFs (any axis turned onto z, an inert tail).
        every_lane_is_the_scalar_rnea_on(&RobotModel::from_file(&root.join("ur5.toml")).unwrap());
        every_lane_is_the_scalar_rnea_on(&RobotModel::from_file(&root.join("xarm7.toml")).unwrap());
    }

    fn every_lane_is_the_scalar_rnea_on(model: &RobotModel) {
        let model = model.clone();
        let mut rng = Rng::new(11);
        let mut data = RneaData::default();
        let mut differing = 0;
        for case in 0..5_000 {
            let scale = [0.0, 0.1, 1.0, 10.0][case % 4];
            let n = model.dof();
            let draw =
                |rng: &mut Rng, s: f64| JointVec::from_fn(|i, _| if i < n { s * rng.uniform(-1.0, 1.0) } else { 0.0 });
            let q: [JointVec; LANES] = std::array::from_fn(|_| draw(&mut rng, 4.0));
            let dq: [JointVec; LANES] = std::array::from_fn(|_| draw(&mut rng, 3.0 * scale));
            let ddq: [JointVec; LANES] = std::array::from_fn(|_| draw(&mut rng, 30.0 * scale));
            for terms in [Terms::ALL, Terms::RIGID, Terms::INERTIAL] {
                // The dispatched routine (AVX2 where the CPU has it) and the portable one.
                let (mut dispatched, mut portable) = ([JointVec::zeros(); LANES], [JointVec::zeros(); LANES]);
                rnea_lanes(&model, refs(&q), refs(&dq), refs(&ddq), terms, &mut dispatched);
                rnea_lanes_impl(&model, refs(&q), refs(&dq), refs(&ddq), terms, &mut portable);
                for (l, i) in (0..LANES).flat_map(|l| (0..MAX_JOINTS).map(move |i| (l, i))) {
                    assert_eq!(dispatched[l][i].to_bits(), portable[l][i].to_bits(), "case {case} lane {l} joint {i}");
                }
                let lanes = dispatched;
                for l in 0..LANES {
                    let scalar = *rnea(&model, &mut data, &q[l], &dq[l], &ddq[l], terms);
                    for i in 0..MAX_JOINTS {
                        let (a, b) = (lanes[l][i], scalar[i]);
                        if a.to_bits() != b.to_bits() {
                            assert!(a == 0.0 && b == 0.0, "case {case} lane {l} joint {i}: {a:e} vs {b:e}");
                            differing += 1;
                        }
                    }
                }
            }
        }
        // Zeros of opposite sign can only come from exactly cancelling sums: rare on random states.
        assert!(differing < 10, "{differing} zeros of opposite sign");
    }
}
