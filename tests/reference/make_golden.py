#!/usr/bin/env python3
"""Golden data from Pinocchio for every model in models/: random states in; H, C, G, J_b and the
energies out. Pinocchio is the independent reference: this script never calls our generator.

The model file is read with tomllib and rebuilt as a Pinocchio kinematic tree:
- the platform as a chain of prismatic x, y, z joints then revolute joints in the model's Euler
  order, so Pinocchio's q and v are exactly our q and qd (Euler-angle rates);
- each arm joint with its placement (origin, roll-pitch-yaw) in its parent and its axis (a
  helical joint as Pinocchio's JointModelHelicalUnaligned with its pitch).
A [[payload]] is appended to the joint of the frame it is fixed to, at the frame's placement.
Rigid-body terms come from Pinocchio (crba, nonLinearEffects, computeGeneralizedGravity); the
springs and dampers are added from their definitions (paper eqs 15-18) through the Jacobians of
the corner points.

An arm read from a URDF file is Pinocchio's own parse of that file (pinocchio.buildModelFromUrdf:
fixed joints and the links they attach merged by Pinocchio), cut to the subtree below the arm's
base link, with the joints the model locks locked by pinocchio.buildReducedModel at their values,
and appended to the platform at the mount (pinocchio.appendModel, which carries the base link's
inertia onto the platform; zeroed unless the model says base_mass = "platform"). Mimic joints are
coordinates of Pinocchio's model; the reduced system is its projection by the coupling matrix S
(q_full = S q + offset, from the URDF's <mimic> tags): H = S^T H_full S, C = S^T C_full(q, S qd),
Jacobians J S, and the forward dynamics solve the reduced H.

The joints' drives: the model file's `armature` is Pinocchio's model.armature (which crba, rnea,
aba and computeKineticEnergy include); `damping` and `friction` (or a URDF's <dynamics>, as
Pinocchio's parser reads them into model.damping and model.friction) are not part of Pinocchio's
dynamics, so their forces d v + f tanh(v / v_s) are added to C here, and d v^2 / 2 to D.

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
    .venv/bin/python tests/reference/make_golden.py [MODEL ...]
It writes tests/golden/<model>.json, for every model or the ones named.
"""

import copy
import json
import pathlib
import sys
import tempfile
import tomllib
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

ROOT = pathlib.Path(__file__).resolve().parents[2]
STATES = 120
DERIVATIVE_STATES = 24
TASK_STATES = 24
# Checked against their twin under plain names (tests/names.rs), not against Pinocchio.
SKIP = {"hostile_names", "plain_names"}
SEED = 2011


def axis_joint(kind, axis, pitch=None):
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    if kind == "helical":
        # Pinocchio's own screw joint: rotation q about the axis, translation pitch * q along it.
        return pin.JointModelHelicalUnaligned(axis, pitch)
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
    platform_joints = []
    platform = spec.get("platform")
    if platform:
        parent = 0
        for axis in "XYZ":
            parent = model.addJoint(parent, getattr(pin, f"JointModelP{axis}")(), pin.SE3.Identity(), f"base_p{axis}")
            platform_joints.append(f"base_p{axis}")
        for k, axis in enumerate(platform["euler_order"].upper()):
            parent = model.addJoint(parent, getattr(pin, f"JointModelR{axis}")(), pin.SE3.Identity(), f"base_r{k}{axis}")
            platform_joints.append(f"base_r{k}{axis}")
        if "urdf" not in platform:
            model.appendBodyToJoint(parent, inertia(platform["mass"], [0, 0, 0], platform["inertia"]), pin.SE3.Identity())
        base = parent
    coupling = Coupling(platform_joints)
    # A platform from URDF: one parse of the file below the platform link, the arms of that file
    # in it (their mounts are where the file puts their base links).
    centre = np.zeros(3)
    if platform and "urdf" in platform:
        model, centre = append_urdf_platform(model, base, spec, coupling)
    for corner in spec.get("corner", []):
        if "link" in corner:
            link = model.frames[model.getFrameId(f"P/{corner['link']}")]
            assert link.parentJoint == base, f"corner link {corner['link']} is not on the platform"
            point = link.placement.translation
        else:
            point = np.asarray(corner["point"], dtype=float)
        frame = pin.Frame(corner["name"], base, pin.SE3(np.eye(3), point), pin.FrameType.OP_FRAME)
        model.addFrame(frame)
    for arm in spec.get("arm", []):
        if "mount" not in arm and "on" not in arm:
            continue  # read with the platform
        parent, mount = carrier(model, spec, base, arm)
        mount = mount * pin.SE3(rotation(arm.get("mount_rpy")), np.asarray(arm.get("mount", [0, 0, 0]), dtype=float))
        if "urdf" in arm:
            model = append_urdf_arm(model, parent, mount, arm, coupling)
            continue
        parent, placement = parent, mount
        for joint in arm["joint"]:
            placement = placement * pin.SE3(rotation(joint.get("origin_rpy")), np.asarray(joint["origin"], dtype=float))
            name = f"{arm['name']}_{joint['name']}"
            jid = model.addJoint(parent, axis_joint(joint["kind"], joint["axis"], joint.get("pitch")), placement, name)
            coupling.coordinates.append(name)
            # The drive: Pinocchio's armature (in crba, rnea, aba and the kinetic energy); its
            # damping and friction, which Pinocchio's dynamics leave out, are added in evaluate.
            v = model.joints[jid].idx_v
            model.armature[v] = joint.get("armature", 0.0)
            model.damping[v] = joint.get("damping", 0.0)
            model.friction[v] = joint.get("friction", 0.0)
            link = joint["link"]
            model.appendBodyToJoint(jid, inertia(link["mass"], link["com"], link["inertia"]), pin.SE3.Identity())
            parent, placement = jid, pin.SE3.Identity()
    corners = [(model.getFrameId(c["name"]), c) for c in spec.get("corner", [])]
    frames = []
    for f in spec.get("frame", []):
        if f.get("body") == "platform":
            parent, mount = base, pin.SE3.Identity()
        else:
            arm = next(a for a in spec["arm"] if a["name"] == f["arm"])
            if "link" in f:
                link = model.frames[model.getFrameId(f"{link_prefix(arm)}/{f['link']}")]
                parent, mount = link.parentJoint, link.placement
            elif "joint" in f:
                parent, mount = model.getJointId(f"{arm['name']}_{f['joint']}"), pin.SE3.Identity()
            else:
                parent, mount = carrier(model, spec, base, arm)
                mount = mount * pin.SE3(rotation(arm.get("mount_rpy")), np.asarray(arm["mount"], dtype=float))
        placement = mount * pin.SE3(rotation(f.get("rpy")), np.asarray(f.get("position", [0, 0, 0]), dtype=float))
        frames.append(model.addFrame(pin.Frame(f["name"], parent, placement, pin.FrameType.OP_FRAME)))
    for payload in spec.get("payload", []):
        frame = model.frames[model.getFrameId(payload["frame"])]
        body = inertia(payload["mass"], payload.get("com", [0.0, 0.0, 0.0]), payload["inertia"])
        model.appendBodyToJoint(frame.parentJoint, body, frame.placement)
    coupling.finish(model)
    coupling.smoothing = spec.get("friction_smoothing", 0.01)
    return model, base, corners, frames, coupling


def link_prefix(arm):
    """The prefix of an arm's URDF links in the Pinocchio model: `P` for an arm read with the
    platform (no mount of its own), the arm's name otherwise."""
    return "P" if "mount" not in arm and "on" not in arm else arm["name"]


def carrier(model, spec, base, arm):
    """The joint and placement an arm's mount is given in: the platform's, or (`on`) the link of
    an earlier arm, by the joint that moves it or by its URDF link."""
    on = arm.get("on")
    if on is None:
        return base, pin.SE3.Identity()
    carrying = next(a for a in spec["arm"] if a["name"] == on["arm"])
    if "link" in on:
        link = model.frames[model.getFrameId(f"{link_prefix(carrying)}/{on['link']}")]
        return link.parentJoint, link.placement
    if "urdf" in carrying:
        return model.getJointId(f"{link_prefix(carrying)}:{on['joint']}"), pin.SE3.Identity()
    return model.getJointId(f"{carrying['name']}_{on['joint']}"), pin.SE3.Identity()


def urdf_tree(root):
    """The joints of a URDF file by name, each link's parent joint, and each link's child joints
    in the file's order."""
    joints = {j.get("name"): j for j in root.findall("joint")}
    parent_joint = {j.find("child").get("link"): j for j in joints.values()}
    children = {}
    for name, j in joints.items():
        children.setdefault(j.find("parent").get("link"), []).append(name)
    return joints, parent_joint, children


def subtree_links(joints, base):
    below = {base}
    changed = True
    while changed:
        changed = False
        for j in joints.values():
            if j.find("parent").get("link") in below and j.find("child").get("link") not in below:
                below.add(j.find("child").get("link"))
                changed = True
    return below


def mimic_tags(joints, names):
    out = {}
    for n in names:
        tag = joints[n].find("mimic")
        if tag is not None:
            out[n] = (tag.get("joint"), float(tag.get("multiplier", 1.0)), float(tag.get("offset", 0.0)))
    return out


MOVING = ("revolute", "continuous", "prismatic")


def tree_roles(root, urdf):
    """What one URDF arm makes of the joints below its base, by the rules docs/model-file.md states:
    the coordinates (the moving joints on the paths from `base` to the `tips`, or to `tip`, or
    every one below `base`; not locked, not mimic joints), in depth-first order with children in
    the file's order; the mimic joints of coordinates; the locked joints with their values
    (`locked`, mimic joints of locked joints, and with `others = "locked"` every other moving
    joint at zero)."""
    joints, parent_joint, children = urdf_tree(root)
    base = urdf["base"]
    below = subtree_links(joints, base)
    moving = {n for n, j in joints.items() if j.get("type") in MOVING and j.find("parent").get("link") in below}
    tips = urdf.get("tips", [urdf["tip"]] if "tip" in urdf else None)
    if tips is None:
        path = set(moving)
    else:
        path = set()
        for tip in tips:
            link = tip
            while link != base:
                path.add(parent_joint[link].get("name"))
                link = parent_joint[link].find("parent").get("link")
    locked = dict(urdf.get("locked", {}))
    mimic = mimic_tags(joints, moving)
    for n, (leader, m, o) in mimic.items():
        if leader in locked and n not in locked:
            locked[n] = m * locked[leader] + o
    # A mimic joint on the path makes its leader a coordinate.
    on_path = {mimic[n][0] if n in mimic else n for n in path if n in moving}
    coordinates = []
    def visit(link):
        for n in children.get(link, []):
            if n in on_path and n not in locked and n not in mimic:
                coordinates.append(n)
            visit(joints[n].find("child").get("link"))
    visit(base)
    followers = {n: v for n, v in mimic.items() if n not in locked and v[0] in coordinates}
    for n in moving - set(locked) - set(coordinates) - set(followers):
        if urdf.get("others") == "locked":
            leader, m, o = mimic.get(n, (None, 0.0, 0.0))
            locked[n] = m * locked.get(leader, 0.0) + o if leader else 0.0
        else:
            raise NotImplementedError(f"joint {n} is neither on the paths, locked nor a mimic joint of one")
    return coordinates, followers, locked


def prefixed_subtree(root, base, prefix):
    """The URDF subtree below `base` as a robot of its own, joints `prefix:name` and links
    `prefix/name` (Pinocchio's frame look-up by name is ambiguous when a joint and a link share a
    name), <mimic> tags removed (the coupling handles them)."""
    joints, _, _ = urdf_tree(root)
    below = subtree_links(joints, base)
    robot = ET.Element("robot", name=prefix)
    for l in root.findall("link"):
        if l.get("name") in below:
            l = copy.deepcopy(l)
            l.set("name", f"{prefix}/{l.get('name')}")
            robot.append(l)
    for n, j in joints.items():
        if j.find("parent").get("link") in below:
            j = copy.deepcopy(j)
            j.set("name", f"{prefix}:{n}")
            for end in ("parent", "child"):
                j.find(end).set("link", f"{prefix}/{j.find(end).get('link')}")
            if j.find("mimic") is not None:
                j.remove(j.find("mimic"))
            robot.append(j)
    with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as f:
        f.write(ET.tostring(robot, encoding="unicode"))
    full = pin.buildModelFromUrdf(f.name)
    pathlib.Path(f.name).unlink()
    return full


def lock(full, prefix, locked):
    q_ref = pin.neutral(full)
    ids = []
    for n, value in sorted(locked.items()):
        jid = full.getJointId(f"{prefix}:{n}")
        ids.append(jid)
        idx, nq = full.joints[jid].idx_q, full.joints[jid].nq
        q_ref[idx:idx + nq] = [value] if nq == 1 else [np.cos(value), np.sin(value)]
    return pin.buildReducedModel(full, ids, q_ref) if ids else full


def append_urdf_platform(model, base, spec, coupling):
    """The platform from its URDF link: Pinocchio's parse of the file below that link, every
    moving joint that no arm of the same file moves (wheels, casters) locked at zero by
    buildReducedModel (which merges their links into the platform link's body), the arms of that
    file (those without a mount) in the same parse; appended with the platform link's frame at
    minus the CM of that body, which Pinocchio's merge gives, so that the platform's coordinates
    are its CM's. Returns the model and the CM."""
    platform = spec["platform"]["urdf"]
    root = ET.parse(ROOT / "models" / platform["file"]).getroot()
    joints, _, _ = urdf_tree(root)
    below = subtree_links(joints, platform["link"])
    moving = {n for n, j in joints.items() if j.get("type") in MOVING and j.find("parent").get("link") in below}
    locked, coordinates, followers = {}, [], {}
    for arm in spec.get("arm", []):
        if "mount" in arm or "on" in arm:
            continue
        if arm["urdf"]["file"] != platform["file"]:
            raise NotImplementedError("an arm without a mount from another file")
        c, f, l = tree_roles(root, arm["urdf"])
        coordinates += c
        followers.update(f)
        locked.update(l)
        coupling.coordinates += [f"P:{n}" for n in c]
    for n in moving - set(coordinates) - set(followers):
        locked.setdefault(n, 0.0)
    for n, (leader, m, o) in followers.items():
        coupling.mimics[f"P:{n}"] = (f"P:{leader}", m, o)
    full = prefixed_subtree(root, platform["link"], "P")
    reduced = lock(full, "P", locked)
    centre = np.asarray(reduced.inertias[0].lever).copy()
    fid = model.addFrame(pin.Frame("P/placement", base, pin.SE3(np.eye(3), -centre), pin.FrameType.OP_FRAME))
    return pin.appendModel(model, reduced, fid, pin.SE3.Identity()), centre


class Coupling:
    """The reduced coordinates of a Pinocchio model with mimic joints: q_full = S q + offset.

    `coordinates` names the joint of each reduced coordinate in order (the platform's six first);
    `mimics` maps a follower joint's name to (leader's name, multiplier, offset). Continuous URDF
    joints are Pinocchio's unbounded joints (q = cos, sin): `full_q` writes their angle so."""

    def __init__(self, platform_joints):
        self.coordinates = list(platform_joints)
        self.mimics = {}

    def finish(self, model):
        self.model = model
        n = len(self.coordinates)
        self.S = np.zeros((model.nv, n))
        self.angles = []  # per Pinocchio joint: (idx_q, nq, column, multiplier, offset)
        for j in range(1, model.njoints):
            name = model.names[j]
            if name in self.coordinates:
                column, multiplier, offset = self.coordinates.index(name), 1.0, 0.0
            else:
                leader, multiplier, offset = self.mimics[name]
                column = self.coordinates.index(leader)
            self.S[model.joints[j].idx_v, column] = multiplier
            self.angles.append((model.joints[j].idx_q, model.joints[j].nq, column, multiplier, offset))
        self.identity = model.nv == n and model.nq == n and np.array_equal(self.S, np.eye(n))

    def full_q(self, q):
        out = np.zeros(self.model.nq)
        for idx_q, nq, column, multiplier, offset in self.angles:
            angle = multiplier * q[column] + offset
            if nq == 1:
                out[idx_q] = angle
            else:
                out[idx_q:idx_q + 2] = [np.cos(angle), np.sin(angle)]
        return out


def append_urdf_arm(model, base, mount, arm, coupling):
    """Appends the URDF subtree below the arm's base link (names prefixed `<arm>:` and `<arm>/`) at the mount;
    the reduced coordinates are those of tree_roles, the locked joints locked by
    buildReducedModel, the mimic joints of coordinates followers in the coupling."""
    urdf = arm["urdf"]
    name = arm["name"]
    root = ET.parse(ROOT / "models" / urdf["file"]).getroot()
    coordinates, followers, locked = tree_roles(root, urdf)
    reduced = lock(prefixed_subtree(root, urdf["base"], name), name, locked)
    if urdf.get("base_mass") != "platform":
        reduced.inertias[0] = pin.Inertia.Zero()
    fid = model.addFrame(pin.Frame(f"{name}/mount", base, mount, pin.FrameType.OP_FRAME))
    out = pin.appendModel(model, reduced, fid, pin.SE3.Identity())
    coupling.coordinates += [f"{name}:{n}" for n in coordinates]
    for n, (leader, m, o) in followers.items():
        coupling.mimics[f"{name}:{n}"] = (f"{name}:{leader}", m, o)
    return out


def random_state(rng, n, has_platform, n_corners):
    q = rng.uniform(-np.pi, np.pi, n)
    if has_platform:
        q[:3] = rng.uniform(-1.0, 1.0, 3)
        # Stay clear of the Euler singularity (middle angle at +-pi/2 for a Tait-Bryan order).
        q[3:6] = rng.uniform(-1.2, 1.2, 3)
    qd = rng.normal(0.0, 1.0, n)
    road = rng.uniform(-0.15, 0.15, n_corners)
    road_rate = rng.uniform(-1.0, 1.0, n_corners)
    return q, qd, road, road_rate


def dynamics(model, data, coupling, q, qd, qdd, tau, suspension, H, C, G):
    """Inverse dynamics by rnea and forward dynamics by aba, with the suspension's generalized
    forces (springs and dampers, as they appear in C + G) added to the rigid body's. With mimic
    joints: S^T rnea(q, S qd, S qdd), and the reduced H solved."""
    if coupling.identity:
        inverse = pin.rnea(model, data, q, qd, qdd) + suspension
        forward = pin.aba(model, data, q, qd, tau - suspension)
        return inverse, forward
    S = coupling.S
    inverse = S.T @ pin.rnea(model, data, coupling.full_q(q), S @ qd, S @ qdd) + suspension
    forward = np.linalg.solve(H, tau - C - G)
    return inverse, forward


def evaluate(model, data, coupling, base, corners, q, qd, road, road_rate):
    S = coupling.S
    v = S @ qd
    q = coupling.full_q(q)
    H = pin.crba(model, data, q)
    H = np.triu(H) + np.triu(H, 1).T
    H = S.T @ H @ S
    nle = pin.nonLinearEffects(model, data, q, v)
    gravity = pin.computeGeneralizedGravity(model, data, q)
    C = S.T @ (nle - gravity)
    G = S.T @ gravity
    T = pin.computeKineticEnergy(model, data, q, v)
    U = pin.computePotentialEnergy(model, data, q)
    # The joints' viscous damping and smoothed Coulomb friction (URDF <dynamics>, or the model
    # file's damping and friction), on the full tree's joint rates, projected.
    C += S.T @ (model.damping * v + model.friction * np.tanh(v / coupling.smoothing))
    D = 0.5 * float(model.damping @ (v * v))
    loads = []
    pin.forwardKinematics(model, data, q, v)
    pin.updateFramePlacements(model, data)
    for i, (fid, corner) in enumerate(corners):
        J = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        Jz = J[2] @ S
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
        Jb = np.vstack([R @ Jb[:3], R @ Jb[3:]]) @ S
    else:
        Jb = np.zeros((6, S.shape[1]))
    return H, C, G, Jb, T, U, D, loads


def task_space(model, data, coupling, frames, q, qd):
    """Every frame's placement, Jacobian and classical acceleration at qdd = 0, and the centre of
    mass with its Jacobian and acceleration at qdd = 0, all in inertial axes."""
    S = coupling.S
    n = S.shape[1]
    v = S @ qd
    q = coupling.full_q(q)
    zero = np.zeros(model.nv)
    pin.forwardKinematics(model, data, q, v, zero)
    pin.updateFramePlacements(model, data)
    out = {"frames": []}
    for fid in frames:
        J = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        pin.forwardKinematics(model, data, q, v, zero)
        a = pin.getFrameClassicalAcceleration(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        placement = data.oMf[fid]
        out["frames"].append({
            "position": placement.translation.tolist(),
            "rotation": placement.rotation.tolist(),
            "jacobian": (np.asarray(J).reshape(6, model.nv) @ S).reshape(6, n).tolist(),
            "bias": np.concatenate([a.linear, a.angular]).tolist(),
        })
    pin.centerOfMass(model, data, q, v, zero)
    out["com"] = data.com[0].tolist()
    out["com_bias"] = data.acom[0].tolist()
    # A 3 x 1 matrix comes back from Eigen as a vector: reshape.
    Jc = np.asarray(pin.jacobianCenterOfMass(model, data, q)).reshape(3, model.nv) @ S
    out["com_jacobian"] = Jc.reshape(3, n).tolist()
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


def derivatives(model, data, coupling, corners, q, qd, qdd, tau, road, road_rate):
    """Partial derivatives of the inverse dynamics (at qdd) and the forward dynamics (at tau)."""
    s, ds_dq, ds_dqd = suspension(model, data, corners, q, qd, road, road_rate)
    # The joints' damping and friction, d v + f tanh(v / v_s), with their slope in v.
    sign = np.tanh(qd / coupling.smoothing)
    s = s + model.damping * qd + model.friction * sign
    ds_dqd = ds_dqd + np.diag(model.damping + model.friction * (1.0 - sign**2) / coupling.smoothing)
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


def rigid_regressor(model, data, spec, q, qd, qdd):
    """Pinocchio's computeJointTorqueRegressor, its columns of each of our bodies in our order:
    the platform's (on the last of its joints), then every arm link's (its joint's), each
    [m, m c, J_xx, J_xy, J_xz, J_yy, J_yz, J_zz] (Pinocchio orders J_xx, J_xy, J_yy, J_xz, J_yz,
    J_zz)."""
    # A 1 x n matrix comes back from Eigen as a vector: reshape.
    Y = np.asarray(pin.computeJointTorqueRegressor(model, data, q, qd, qdd)).reshape(model.nv, -1).copy()
    bodies = []
    if spec.get("platform"):
        bodies.append(6)
    for arm in spec.get("arm", []):
        for joint in arm.get("joint", []):
            bodies.append(model.getJointId(f"{arm['name']}_{joint['name']}"))
    order = [0, 1, 2, 3, 4, 5, 7, 6, 8, 9]
    columns = [10 * (j - 1) + k for j in bodies for k in order]
    return Y[:, columns]


def main():
    out_dir = ROOT / "tests" / "golden"
    out_dir.mkdir(parents=True, exist_ok=True)
    only = set(sys.argv[1:])
    for path in sorted((ROOT / "models").glob("*.toml")):
        if "." in path.stem or path.stem in SKIP or (only and path.stem not in only):
            continue
        spec = tomllib.loads(path.read_text())
        model, base, corners, frames, coupling = build(spec)
        data = model.createData()
        n = coupling.S.shape[1]
        if spec.get("derivatives") and not coupling.identity:
            raise NotImplementedError(f"{path.name}: derivatives of a model with mimic or continuous joints")
        rng = np.random.default_rng(SEED)
        states = []
        for _ in range(STATES):
            q, qd, road, road_rate = random_state(rng, n, bool(spec.get("platform")), len(corners))
            H, C, G, Jb, T, U, D, loads = evaluate(model, data, coupling, base, corners, q, qd, road, road_rate)
            qdd = rng.normal(0.0, 1.0, n)
            tau = rng.normal(0.0, 100.0, n)
            rigid = coupling.S.T @ pin.nonLinearEffects(model, data, coupling.full_q(q), coupling.S @ qd)
            inverse, forward = dynamics(model, data, coupling, q, qd, qdd, tau, C + G - rigid, H, C, G)
            state = {
                "q": q.tolist(), "qd": qd.tolist(), "road": road.tolist(), "road_rate": road_rate.tolist(),
                "mass_matrix": H.tolist(), "velocity_terms": C.tolist(), "gravity_terms": G.tolist(),
                "platform_jacobian": Jb.tolist(),
                "kinetic_energy": T, "potential_energy": U, "dissipation": D,
                "qdd": qdd.tolist(), "inverse_dynamics": inverse.tolist(),
                "tau": tau.tolist(), "forward_dynamics": forward.tolist(),
            }
            if len(states) < TASK_STATES:
                state["task_space"] = task_space(model, data, coupling, frames, q, qd)
                state["task_space"]["wheel_loads"] = loads
            if spec.get("regressor") and coupling.identity and len(states) < TASK_STATES:
                state["rigid_regressor"] = rigid_regressor(model, data, spec, q, qd, qdd).tolist()
            if spec.get("derivatives") and len(states) < DERIVATIVE_STATES:
                state["derivatives"] = derivatives(model, data, coupling, corners, q, qd, qdd, tau, road, road_rate)
            states.append(state)
        golden = {
            "model": f"models/{path.name}",
            "reference": f"pinocchio {pin.__version__}",
            "seed": SEED,
            "states": states,
        }
        target = out_dir / f"{spec['name']}.json"
        target.write_text(json.dumps(golden, indent=1) + "\n")
        print(f"wrote {target.relative_to(ROOT)}: {len(states)} states, {n} coordinates (Pinocchio nq = {model.nq}, nv = {model.nv})")


if __name__ == "__main__":
    main()
