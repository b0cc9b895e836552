#!/usr/bin/env python3
"""The arms' initial angles of models/two_puma6.carry.toml: both hands on the ends of the
object, a bar 0.25 m long along the platform's y axis, its centre at (1.0, 0.0, 1.0) m in the
platform frame (at rest, level): arm 1's flange at y = +0.125 facing -y, arm 2's at y = -0.125
facing +y. Damped least-squares steps on Pinocchio's frame Jacobians (make_golden's model of the
file), from the Toolbox's nominal pose qn (arm forward, elbow up). Prints the [initial] q entries.
"""

import pathlib
import sys
import tomllib

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import make_golden  # noqa: E402


def main():
    spec = tomllib.loads((make_golden.ROOT / "models" / "two_puma6.toml").read_text())
    model, _, _, _, _ = make_golden.build(spec)
    data = model.createData()
    q = np.zeros(model.nv)
    q[2] = 0.0
    guess = [0.0, np.pi / 4, -np.pi, 0.0, np.pi / 4, 0.0]  # the Toolbox's nominal pose qn
    q[6:12] = guess
    q[12:18] = guess
    # Flange axes: z along the bar towards the other hand, x down.
    targets = {
        "a1_tool": (np.array([1.0, 0.125, 1.0]), np.array([[0.0, 0.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]])),
        "a2_tool": (np.array([1.0, -0.125, 1.0]), np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]])),
    }
    for name, (p, R) in targets.items():
        # The remaining column: y = z x x.
        R[:, 1] = np.cross(R[:, 2], R[:, 0])
        targets[name] = pin.SE3(R, p)
    for arm, frame in (("a1", "a1_tool"), ("a2", "a2_tool")):
        fid = model.getFrameId(frame)
        columns = [model.joints[model.getJointId(f"{arm}_q{k}")].idx_v for k in range(1, 7)]
        for _ in range(200):
            pin.forwardKinematics(model, data, q)
            pin.updateFramePlacements(model, data)
            error = pin.log6(data.oMf[fid].actInv(targets[frame])).vector
            if np.linalg.norm(error) < 1e-13:
                break
            J = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL)[:, columns]
            step = J.T @ np.linalg.solve(J @ J.T + 1e-8 * np.eye(6), error)
            q[columns] += step
        print(f"# {frame}: pose error {np.linalg.norm(error):.1e}")
    q = (q + np.pi) % (2 * np.pi) - np.pi
    names = [f"{arm}_q{k}" for arm in ("a1", "a2") for k in range(1, 7)]
    print("q = { " + ", ".join(f"{n} = {q[6 + i]:.15f}" for i, n in enumerate(names)) + " }")


if __name__ == "__main__":
    main()
