#!/usr/bin/env python3
"""Golden data from Pinocchio for every model in models/: random states in; H, C, G, J_b and the
energies out. Pinocchio is the independent reference: this script never calls our generator.

The model file is read with tomllib and rebuilt as a Pinocchio kinematic tree:
- the platform as a chain of prismatic x, y, z joints then revolute joints in the model's Euler
  order, so Pinocchio's q and v are exactly our q and qd (Euler-angle rates);
- each arm joint with its placement (origin, roll-pitch-yaw) in its parent and its axis.
Rigid-body terms come from Pinocchio (crba, nonLinearEffects, computeGeneralizedGravity); the
springs and dampers are added from their definitions (paper eqs 15-18) through the Jacobians of
the corner points.

The first TASK_STATES states also carry the task space: every [[frame]]'s placement (oMf), its
Jacobian (LOCAL_WORLD_ALIGNED) and classical acceleration at qdd = 0, the centre of mass with its
Jacobian and acceleration at qdd = 0 (centerOfMass, jacobianCenterOfMass), the total mass, and the
wheel loads (each corner's spring-damper force K d + C d').

For models with `derivatives = true`, the first DERIVATIVE_STATES states also carry the partial
derivatives of the inverse and forward dynamics: Pinocchio's computeRNEADerivatives and
computeABADerivatives for the rigid body, plus the suspension's, written out from its
generalized force s = -sum (k d + c d') g (g the gradient of a corner's height, Pinocchio's
Jacobian row) with the Hessian of each corner's height from fourth-order differences of
Pinocchio's Jacobian (error ~1e-13).

Run from the workspace root:
    python3 -m venv .venv && .venv/bin/pip install -r tests/reference/requirements.txt
    .venv/bin/python tests/reference/make_golden.py
It writes tests/golden/<model>.json.
"""

import json
import pathlib
import tomllib

import numpy as np
import pinocchio as pin

ROOT = pathlib.Path(__file__).resolve().parents[2]
STATES = 120
DERIVATIVE_STATES = 24
TASK_STATES = 24
# Checked against their twin under plain names (tests/names.rs), not against Pinocchio.
SKIP = {"hostile_names", "plain_names"}
SEED = 2011


def axis_joint(kind, axis):
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    unit = {(1, 0, 0): "X", (0, 1, 0): "Y", (0, 0, 1): "Z"}.get(tuple(axis))
    if kind == "revolute":
        return getattr(pin, f"JointModelR{unit}")() if unit else pin.JointModelRevoluteUnaligned(axis)
    return getattr(pin, f"JointModelP{unit}")() if unit else pin.JointModelPrismaticUnaligned(axis)


def rotation(rpy):
    return pin.rpy.rpyToMatrix(*rpy) if rpy is not None else np.eye(3)


def inertia(mass, com, matrix):
    return pin.Inertia(mass, np.asarray(com, dtype=float), np.asarray(matrix, dtype=float))


def build(spec):
    model = pin.Model()
    model.gravity.linear = np.asarray(spec["gravity"], dtype=float)
    base = 0
    platform = spec.get("platform")
    if platform:
        parent = 0
        for axis in "XYZ":
            parent = model.addJoint(parent, getattr(pin, f"JointModelP{axis}")(), pin.SE3.Identity(), f"base_p{axis}")
        for axis in platform["euler_order"].upper():
            parent = model.addJoint(parent, getattr(pin, f"JointModelR{axis}")(), pin.SE3.Identity(), f"base_r{axis}")
        model.appendBodyToJoint(parent, inertia(platform["mass"], [0, 0, 0], platform["inertia"]), pin.SE3.Identity())
        base = parent
    corners = []
    for corner in spec.get("corner", []):
        frame = pin.Frame(corner["name"], base, pin.SE3(np.eye(3), np.asarray(corner["point"], dtype=float)), pin.FrameType.OP_FRAME)
        corners.append((model.addFrame(frame), corner))
    for arm in spec.get("arm", []):
        mount = pin.SE3(rotation(arm.get("mount_rpy")), np.asarray(arm["mount"], dtype=float))
        parent, placement = base, mount
        for joint in arm["joint"]:
            placement = placement * pin.SE3(rotation(joint.get("origin_rpy")), np.asarray(joint["origin"], dtype=float))
            jid = model.addJoint(parent, axis_joint(joint["kind"], joint["axis"]), placement, f"{arm['name']}_{joint['name']}")
            link = joint["link"]
            model.appendBodyToJoint(jid, inertia(link["mass"], link["com"], link["inertia"]), pin.SE3.Identity())
            parent, placement = jid, pin.SE3.Identity()
    frames = []
    for f in spec.get("frame", []):
        if f.get("body") == "platform":
            parent, mount = base, pin.SE3.Identity()
        else:
            arm = next(a for a in spec["arm"] if a["name"] == f["arm"])
            if "joint" in f:
                parent, mount = model.getJointId(f"{arm['name']}_{f['joint']}"), pin.SE3.Identity()
            else:
                parent = base
                mount = pin.SE3(rotation(arm.get("mount_rpy")), np.asarray(arm["mount"], dtype=float))
        placement = mount * pin.SE3(rotation(f.get("rpy")), np.asarray(f.get("position", [0, 0, 0]), dtype=float))
        frames.append(model.addFrame(pin.Frame(f["name"], parent, placement, pin.FrameType.OP_FRAME)))
    return model, base, corners, frames


def random_state(rng, model, has_platform, n_corners):
    nq = model.nq
    q = rng.uniform(-np.pi, np.pi, nq)
    if has_platform:
        q[:3] = rng.uniform(-1.0, 1.0, 3)
        # Stay clear of the Euler singularity (middle angle at +-pi/2 for a Tait-Bryan order).
        q[3:6] = rng.uniform(-1.2, 1.2, 3)
    qd = rng.normal(0.0, 1.0, nq)
    road = rng.uniform(-0.15, 0.15, n_corners)
    road_rate = rng.uniform(-1.0, 1.0, n_corners)
    return q, qd, road, road_rate


def dynamics(model, data, q, qd, qdd, tau, suspension):
    """Inverse dynamics by rnea and forward dynamics by aba, with the suspension's generalized
    forces (springs and dampers, as they appear in C + G) added to the rigid body's."""
    inverse = pin.rnea(model, data, q, qd, qdd) + suspension
    forward = pin.aba(model, data, q, qd, tau - suspension)
    return inverse, forward


def evaluate(model, data, base, corners, q, qd, road, road_rate):
    H = pin.crba(model, data, q)
    H = np.triu(H) + np.triu(H, 1).T
    nle = pin.nonLinearEffects(model, data, q, qd)
    gravity = pin.computeGeneralizedGravity(model, data, q)
    C = nle - gravity
    G = gravity.copy()
    T = pin.computeKineticEnergy(model, data, q, qd)
    U = pin.computePotentialEnergy(model, data, q)
    D = 0.0
    loads = []
    pin.forwardKinematics(model, data, q, qd)
    pin.updateFramePlacements(model, data)
    for i, (fid, corner) in enumerate(corners):
        J = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        Jz = J[2]
        z = data.oMf[fid].translation[2]
        deflection = corner["free_length"] - (z - road[i])
        deflection_rate = -(Jz @ qd - road_rate[i])
        G += corner["stiffness"] * deflection * (-Jz)
        C += corner["damping"] * deflection_rate * (-Jz)
        U += 0.5 * corner["stiffness"] * deflection**2
        D += 0.5 * corner["damping"] * deflection_rate**2
        loads.append(corner["stiffness"] * deflection + corner["damping"] * deflection_rate)
    if base:
        Jb = pin.computeJointJacobian(model, data, q, base)
        # computeJointJacobian is in the joint's LOCAL frame: rotate both halves to the world.
        R = data.oMi[base].rotation
        Jb = np.vstack([R @ Jb[:3], R @ Jb[3:]])
    else:
        Jb = np.zeros((6, model.nv))
    return H, C, G, Jb, T, U, D, loads


def task_space(model, data, frames, q, qd):
    """Every frame's placement, Jacobian and classical acceleration at qdd = 0, and the centre of
    mass with its Jacobian and acceleration at qdd = 0, all in inertial axes."""
    zero = np.zeros(model.nv)
    pin.forwardKinematics(model, data, q, qd, zero)
    pin.updateFramePlacements(model, data)
    out = {"frames": []}
    for fid in frames:
        J = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        pin.forwardKinematics(model, data, q, qd, zero)
        a = pin.getFrameClassicalAcceleration(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        placement = data.oMf[fid]
        out["frames"].append({
            "position": placement.translation.tolist(),
            "rotation": placement.rotation.tolist(),
            "jacobian": np.asarray(J).reshape(6, model.nv).tolist(),
            "bias": np.concatenate([a.linear, a.angular]).tolist(),
        })
    pin.centerOfMass(model, data, q, qd, zero)
    out["com"] = data.com[0].tolist()
    out["com_bias"] = data.acom[0].tolist()
    # A 3 x 1 matrix comes back from Eigen as a vector: reshape.
    out["com_jacobian"] = np.asarray(pin.jacobianCenterOfMass(model, data, q)).reshape(3, model.nv).tolist()
    out["total_mass"] = pin.computeTotalMass(model)
    return out


def corner_height_gradient(model, data, fid, q):
    J = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    return J[2].copy()


def corner_height_hessian(model, data, fid, q, step=1e-3):
    """Fourth-order central differences of the corner height's gradient (Pinocchio's Jacobian)."""
    H = np.zeros((model.nv, model.nv))
    for j in range(model.nv):
        def at(s):
            x = q.copy()
            x[j] += s * step
            return corner_height_gradient(model, data, fid, x)
        H[:, j] = (8.0 * (at(1) - at(-1)) - (at(2) - at(-2))) / (12.0 * step)
    return 0.5 * (H + H.T)


def suspension(model, data, corners, q, qd, road, road_rate):
    """The suspension's generalized force s (as it enters C + G) and its derivatives."""
    s = np.zeros(model.nv)
    ds_dq = np.zeros((model.nv, model.nv))
    ds_dqd = np.zeros((model.nv, model.nv))
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    heights = [data.oMf[fid].translation[2] for fid, _ in corners]
    for i, (fid, corner) in enumerate(corners):
        k, c = corner["stiffness"], corner["damping"]
        g = corner_height_gradient(model, data, fid, q)
        Hz = corner_height_hessian(model, data, fid, q)
        deflection = corner["free_length"] - (heights[i] - road[i])
        rate = -(g @ qd - road_rate[i])
        force = k * deflection + c * rate
        s -= force * g
        ds_dq += np.outer(g, k * g + c * (Hz @ qd)) - force * Hz
        ds_dqd += c * np.outer(g, g)
    return s, ds_dq, ds_dqd


def derivatives(model, data, corners, q, qd, qdd, tau, road, road_rate):
    """Partial derivatives of the inverse dynamics (at qdd) and the forward dynamics (at tau)."""
    s, ds_dq, ds_dqd = suspension(model, data, corners, q, qd, road, road_rate)
    # The returned arrays are views of buffers in `data` that the next call overwrites: copy.
    dtau_dq, dtau_dv, M = (x.copy() for x in pin.computeRNEADerivatives(model, data, q, qd, qdd))
    M = np.triu(M) + np.triu(M, 1).T
    dqdd_dq, dqdd_dv, Minv = (x.copy() for x in pin.computeABADerivatives(model, data, q, qd, tau - s))
    Minv = np.triu(Minv) + np.triu(Minv, 1).T
    return {
        "dtau_dq": (dtau_dq + ds_dq).tolist(),
        "dtau_dqd": (dtau_dv + ds_dqd).tolist(),
        "dtau_dqdd": M.tolist(),
        "dqdd_dq": (dqdd_dq - Minv @ ds_dq).tolist(),
        "dqdd_dqd": (dqdd_dv - Minv @ ds_dqd).tolist(),
        "dqdd_dtau": Minv.tolist(),
    }


def main():
    out_dir = ROOT / "tests" / "golden"
    out_dir.mkdir(parents=True, exist_ok=True)
    for path in sorted((ROOT / "models").glob("*.toml")):
        if "." in path.stem or path.stem in SKIP:
            continue
        spec = tomllib.loads(path.read_text())
        model, base, corners, frames = build(spec)
        data = model.createData()
        rng = np.random.default_rng(SEED)
        states = []
        for _ in range(STATES):
            q, qd, road, road_rate = random_state(rng, model, bool(spec.get("platform")), len(corners))
            H, C, G, Jb, T, U, D, loads = evaluate(model, data, base, corners, q, qd, road, road_rate)
            qdd = rng.normal(0.0, 1.0, model.nv)
            tau = rng.normal(0.0, 100.0, model.nv)
            rigid = pin.nonLinearEffects(model, data, q, qd)
            inverse, forward = dynamics(model, data, q, qd, qdd, tau, C + G - rigid)
            state = {
                "q": q.tolist(), "qd": qd.tolist(), "road": road.tolist(), "road_rate": road_rate.tolist(),
                "mass_matrix": H.tolist(), "velocity_terms": C.tolist(), "gravity_terms": G.tolist(),
                "platform_jacobian": Jb.tolist(),
                "kinetic_energy": T, "potential_energy": U, "dissipation": D,
                "qdd": qdd.tolist(), "inverse_dynamics": inverse.tolist(),
                "tau": tau.tolist(), "forward_dynamics": forward.tolist(),
            }
            if len(states) < TASK_STATES:
                state["task_space"] = task_space(model, data, frames, q, qd)
                state["task_space"]["wheel_loads"] = loads
            if spec.get("derivatives") and len(states) < DERIVATIVE_STATES:
                state["derivatives"] = derivatives(model, data, corners, q, qd, qdd, tau, road, road_rate)
            states.append(state)
        golden = {
            "model": f"models/{path.name}",
            "reference": f"pinocchio {pin.__version__}",
            "seed": SEED,
            "states": states,
        }
        target = out_dir / f"{spec['name']}.json"
        target.write_text(json.dumps(golden, indent=1) + "\n")
        print(f"wrote {target.relative_to(ROOT)}: {len(states)} states, nq = {model.nq}")


if __name__ == "__main__":
    main()
