#!/usr/bin/env python3
"""Writes the Pinocchio reference of a URDF robot's dynamics, for tests/urdf_dynamics.rs.

For seeded random states (q, dq, ddq) of the chain, Pinocchio's inverse dynamics (RNEA), its
gravity torques, its mass matrix (CRBA) and the flange position, as JSON. safezones' own
`dynamics` command must give the same numbers on the same URDF. For power and force limiting,
each state also holds a seeded unit direction u (its own generator, so the states are those of
the first version of this script), the flange's linear Jacobian J_v (world-aligned), M^-1 and
the reflected mass 1 / (u^T J_v M^-1 J_v^T u) that `safezones pfl mass` must give.

    python3 -m venv /tmp/pin && /tmp/pin/bin/pip install pin==4.1.0 numpy
    /tmp/pin/bin/python tools/pinocchio-reference.py \
        robots/example-robot-data/ur_description/urdf/ur5_robot.urdf tool0 9.81 \
        tests/reference/pinocchio-ur5.json
    /tmp/pin/bin/python tools/pinocchio-reference.py \
        robots/example-robot-data/xarm_description/urdf/xarm7.urdf link7 9.81 \
        tests/reference/pinocchio-xarm7.json

Any URDF: a joint held fixed is given as JOINT=VALUE after the output file (Pinocchio's
buildReducedModel at that value); a continuous joint (Pinocchio's cos/sin pair) is drawn as
an angle within one turn, and the JSON holds angles, one per moving joint, as `safezones
dynamics` reads them:

    /tmp/pin/bin/python tools/pinocchio-reference.py \
        robots/example-robot-data/z1_description/urdf/z1.urdf link06 9.81 \
        tests/reference/pinocchio-z1.json jointGripper=0
"""
import json
import sys

import numpy as np
import pinocchio as pin

STATES = 50
SEED = 2022


def configuration(model, angles):
    """Pinocchio's q for one angle (or position) per moving joint: cos/sin for a continuous one."""
    q = pin.neutral(model)
    for j in range(1, model.njoints):
        joint = model.joints[j]
        a = angles[joint.idx_v]
        if joint.nq == 2:
            q[joint.idx_q:joint.idx_q + 2] = [np.cos(a), np.sin(a)]
        else:
            q[joint.idx_q] = a
    return q


def main(urdf, flange, gravity, out, *locks):
    model = pin.buildModelFromUrdf(urdf)
    if locks:
        values = dict((k, float(v)) for k, v in (lock.split("=") for lock in locks))
        ids = [model.getJointId(name) for name in values]
        q_lock = pin.neutral(model)
        for name, v in values.items():
            q_lock[model.joints[model.getJointId(name)].idx_q] = v
        model = pin.buildReducedModel(model, ids, q_lock)
    model.gravity.linear = np.array([0.0, 0.0, -float(gravity)])
    data = model.createData()
    frame = model.getFrameId(flange)
    rng = np.random.default_rng(SEED)
    directions = np.random.default_rng(SEED + 1)
    continuous = any(model.joints[j].nq == 2 for j in range(1, model.njoints))
    if continuous:
        # One angle per joint; a continuous joint's range one turn.
        lo = np.array([-np.pi] * model.nv)
        hi = np.array([np.pi] * model.nv)
        for j in range(1, model.njoints):
            joint = model.joints[j]
            if joint.nq == 1:
                lo[joint.idx_v] = max(model.lowerPositionLimit[joint.idx_q], -np.pi)
                hi[joint.idx_v] = min(model.upperPositionLimit[joint.idx_q], np.pi)
    else:
        lo = np.maximum(model.lowerPositionLimit, -np.pi)
        hi = np.minimum(model.upperPositionLimit, np.pi)
    states = []
    for k in range(STATES):
        # Rest, then states from slow to well beyond the limits.
        scale = [0.0, 0.3, 1.0, 3.0][k % 4]
        angles = rng.uniform(lo, hi)
        q = configuration(model, angles) if continuous else angles
        dq = scale * rng.uniform(-1.0, 1.0, model.nv) * model.velocityLimit
        ddq = scale * rng.uniform(-10.0, 10.0, model.nv)
        tau = pin.rnea(model, data, q, dq, ddq)
        g = pin.computeGeneralizedGravity(model, data, q)
        m = pin.crba(model, data, q)
        m = np.triu(m) + np.triu(m, 1).T
        pin.framesForwardKinematics(model, data, q)
        u = directions.normal(size=3)
        u /= np.linalg.norm(u)
        pin.computeJointJacobians(model, data, q)
        jac = pin.getFrameJacobian(model, data, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3, :]
        m_inv = pin.computeMinverse(model, data, q)
        m_inv = np.triu(m_inv) + np.triu(m_inv, 1).T
        w = jac.T @ u
        states.append({
            "q": angles.tolist(), "dq": dq.tolist(), "ddq": ddq.tolist(),
            "tau": tau.tolist(), "g": g.tolist(), "mass_matrix": m.tolist(),
            "flange": data.oMf[frame].translation.tolist(),
            "direction": u.tolist(), "jacobian": jac.tolist(), "mass_matrix_inverse": m_inv.tolist(),
            "reflected_mass_kg": float(1.0 / (w @ m_inv @ w)),
        })
    record = {
        "source": f"pinocchio {pin.__version__}, tools/pinocchio-reference.py, seed {SEED}",
        "urdf": urdf, "flange_link": flange, "gravity_mps2": float(gravity),
        "joints": [model.names[i] for i in range(1, model.njoints)],
        "states": states,
    }
    if locks:
        record["locked"] = list(locks)
    with open(out, "w") as f:
        json.dump(record, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    if len(sys.argv) < 5:
        sys.exit(__doc__)
    main(*sys.argv[1:])
