#!/usr/bin/env python3
"""Golden data for the constrained dynamics of models/two_puma6.toml: Pinocchio's
constraintDynamics with a loop-closure RigidConstraintModel between the two tool frames (a1_tool,
a2_tool), CONTACT_6D (weld) and CONTACT_3D (point), at random states that satisfy the constraint.

Each state: q random; the constraint's placements are the tools' at q (the weld keeps their
relative placement; the point keeps a2_tool's origin at the point of a1's flange where it is), so
the position error is zero; qd random, projected onto the null space of Pinocchio's constraint
Jacobian, so the velocity error is zero too; tau random. At such a state the constrained qdd is
the same for every formulation of the constraint, and so is the generalized constraint force
Jc^T lambda = H qdd + C + G - tau, which is stored with qdd (lambda itself depends on the frame
Pinocchio expresses it in). The suspension's springs and dampers, which Pinocchio's model has
not, enter as the generalized force s of make_golden (tau - s is what Pinocchio sees).

Run from the workspace root, after make_golden.py's setup:
    .venv/bin/python tests/reference/make_constraints.py
It writes tests/golden/two_puma6_constraints.json.
"""

import json
import sys
import pathlib
import tomllib

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import make_golden  # noqa: E402

STATES = 20
SEED = 16


def main():
    path = make_golden.ROOT / "models" / "two_puma6.toml"
    spec = tomllib.loads(path.read_text())
    model, base, corners, frames, coupling = make_golden.build(spec)
    data = model.createData()
    a, b = (model.getFrameId(n) for n in ("a1_tool", "a2_tool"))
    rng = np.random.default_rng(SEED)
    out = []
    for kind in ("weld", "point"):
        for _ in range(STATES):
            q, qd, road, road_rate = make_golden.random_state(rng, model.nv, True, len(corners))
            pin.forwardKinematics(model, data, q)
            pin.updateFramePlacements(model, data)
            fa, fb = model.frames[a], model.frames[b]
            if kind == "weld":
                contact = pin.ContactType.CONTACT_6D
                # Joint 1's contact frame: a1_tool; joint 2's: where a1_tool is, on a2's body.
                placement_a = fa.placement
                placement_b = data.oMi[fb.parentJoint].inverse() * data.oMf[a]
            else:
                contact = pin.ContactType.CONTACT_3D
                # a2_tool's origin, and the point of a1's flange body that is there now.
                placement_b = fb.placement
                placement_a = data.oMi[fa.parentJoint].inverse() * pin.SE3(np.eye(3), data.oMf[b].translation)
            constraint = pin.RigidConstraintModel(contact, model, fa.parentJoint, placement_a, fb.parentJoint,
                                                  placement_b, pin.ReferenceFrame.LOCAL)
            # Pinocchio's Baumgarte corrector is off by default (Kp = Kd = 0); the state has no
            # error to correct anyway.
            gains = constraint.m_baumgarte_parameters
            assert not np.any(gains.Kp) and not np.any(gains.Kd), (gains.Kp, gains.Kd)
            models = pin.StdVec_RigidConstraintModel()
            models.append(constraint)
            datas = pin.StdVec_RigidConstraintData()
            datas.append(constraint.createData())
            pin.initConstraintDynamics(model, data, models, datas)
            # The constraint's Jacobian is filled by a first solve at this state.
            prox = pin.ProximalSettings(1e-14, 1e-12, 100)
            pin.constraintDynamics(model, data, q, qd, np.zeros(model.nv), models, datas, prox)
            Jc = pin.getConstraintsJacobian(model, data, models, datas)
            assert np.abs(Jc).max() > 0.1, "a constraint Jacobian"
            qd = qd - np.linalg.pinv(Jc) @ (Jc @ qd)
            H, C, G, *_ = make_golden.evaluate(model, data, coupling, base, corners, q, qd, road, road_rate)
            rigid = pin.nonLinearEffects(model, data, q, qd)
            suspension = C + G - rigid
            tau = rng.normal(0.0, 100.0, model.nv)
            qdd = pin.constraintDynamics(model, data, q, qd, tau - suspension, models, datas, prox)
            generalized = pin.rnea(model, data, q, qd, qdd) + suspension - tau
            out.append({
                "kind": kind, "q": q.tolist(), "qd": qd.tolist(), "road": road.tolist(),
                "road_rate": road_rate.tolist(), "tau": tau.tolist(), "qdd": qdd.tolist(),
                "generalized": generalized.tolist(),
                "velocity_error": float(np.abs(Jc @ qd).max()),
            })
    target = make_golden.ROOT / "tests" / "golden" / "two_puma6_constraints.json"
    golden = {"model": "models/two_puma6.toml", "reference": f"pinocchio {pin.__version__}",
              "frames": ["a1_tool", "a2_tool"], "seed": SEED, "states": out}
    target.write_text(json.dumps(golden, indent=1) + "\n")
    print(f"wrote {target.relative_to(make_golden.ROOT)}: {len(out)} states")


if __name__ == "__main__":
    main()
