#!/usr/bin/env python3
"""Reference trajectory of the paper's verification scenario, made without our code.

The scenario is read from docs/paper-system.md ("The verification scenario"), written out here by hand:
- arms prescribed: q1 = 0, q2 = 0.15 sin(8t), q3 = 0.2 sin(4t), both arms;
- the platform's six coordinates free under gravity, springs, dampers and the road
  h_i(t) = a_i sin(2 pi / lambda (v t + s_i)), s = +1 front, -1 rear, v = 2, lambda = 0.6,
  a = (0.09, 0.08, 0.12, 0.16);
- initial state: static equilibrium on flat ground with the arms at 0 (x = y = yaw = 0; z, roll,
  pitch solved), x' = 2 m/s, every other platform rate 0.

The rigid-body terms are Pinocchio's (crba for H, nonLinearEffects for the rigid part of C + G,
rnea for the arm torques), on the model rebuilt from models/two_puma.toml by make_golden.build;
the springs and dampers come from their definitions (paper eqs 15-18) through the corner
Jacobians; scipy's solve_ivp (DOP853, rtol = atol = 1e-12) integrates.

Run from the workspace root (see make_golden.py for the environment):
    .venv/bin/python tests/reference/simulate_paper.py
It writes tests/golden/two_puma_paper.csv.
"""

import pathlib
import sys
import tomllib

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from make_golden import ROOT, build  # noqa: E402

AMPLITUDES = np.array([0.09, 0.08, 0.12, 0.16])
OFFSETS = np.array([1.0, 1.0, -1.0, -1.0])
SPEED = 2.0
WAVELENGTH = 0.6
DURATION = 5.0
INTERVAL = 0.01


def road(t):
    k = 2.0 * np.pi / WAVELENGTH
    phase = k * (SPEED * t + OFFSETS)
    return AMPLITUDES * np.sin(phase), AMPLITUDES * k * SPEED * np.cos(phase)


def arm_motion(t):
    """q, qd, qdd of the six arm joints (a1_q1..q3, a2_q1..q3)."""
    one = np.array([0.0, 0.15 * np.sin(8 * t), 0.2 * np.sin(4 * t)])
    one_d = np.array([0.0, 1.2 * np.cos(8 * t), 0.8 * np.cos(4 * t)])
    one_dd = np.array([0.0, -9.6 * np.sin(8 * t), -3.2 * np.sin(4 * t)])
    return np.tile(one, 2), np.tile(one_d, 2), np.tile(one_dd, 2)


class Platform:
    def __init__(self):
        spec = tomllib.loads((ROOT / "models" / "two_puma.toml").read_text())
        self.model, self.base, self.corners, _, _ = build(spec)
        self.data = self.model.createData()

    def suspension(self, q, v, h, hd):
        """Generalized forces of springs and dampers, as they enter on the right-hand side."""
        force = np.zeros(self.model.nv)
        pin.forwardKinematics(self.model, self.data, q, v)
        pin.updateFramePlacements(self.model, self.data)
        for i, (fid, corner) in enumerate(self.corners):
            jz = pin.computeFrameJacobian(self.model, self.data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[2]
            z = self.data.oMf[fid].translation[2]
            deflection = corner["free_length"] - (z - h[i])
            rate = -(jz @ v - hd[i])
            # -dU/dq - dD/dqd with U = K delta^2 / 2, D = C delta'^2 / 2 and d delta/dq = -jz.
            force += corner["stiffness"] * deflection * jz + corner["damping"] * rate * jz
        return force

    def accelerations(self, t, q, v):
        h, hd = road(t)
        _, _, a_arm = arm_motion(t)
        H = pin.crba(self.model, self.data, q)
        H = np.triu(H) + np.triu(H, 1).T
        rhs = self.suspension(q, v, h, hd) - pin.nonLinearEffects(self.model, self.data, q, v)
        a_free = np.linalg.solve(H[:6, :6], rhs[:6] - H[:6, 6:] @ a_arm)
        return np.concatenate([a_free, a_arm])

    def full_state(self, t, y):
        q_arm, v_arm, _ = arm_motion(t)
        return np.concatenate([y[:6], q_arm]), np.concatenate([y[6:], v_arm])

    def rhs(self, t, y):
        q, v = self.full_state(t, y)
        return np.concatenate([v[:6], self.accelerations(t, q, v)[:6]])

    def equilibrium(self):
        def residual(unknowns):
            q = np.zeros(self.model.nq)
            q[[2, 4, 5]] = unknowns
            v = np.zeros(self.model.nv)
            forces = pin.computeGeneralizedGravity(self.model, self.data, q) - self.suspension(q, v, np.zeros(4), np.zeros(4))
            return forces[[2, 4, 5]]

        solution, info, ok, message = fsolve(residual, [0.5, 0.0, 0.0], xtol=1e-15, full_output=True)
        assert ok == 1, message
        return solution


def main():
    platform = Platform()
    z, roll, pitch = platform.equilibrium()
    y0 = np.array([0.0, 0.0, z, 0.0, roll, pitch, SPEED, 0, 0, 0, 0, 0], dtype=float)
    times = np.round(np.arange(0.0, DURATION + INTERVAL / 2, INTERVAL), 10)
    solution = solve_ivp(platform.rhs, (0.0, DURATION), y0, method="DOP853", t_eval=times, rtol=1e-12, atol=1e-12)
    assert solution.success, solution.message
    names = ["x", "y", "z", "yaw", "roll", "pitch"]
    arms = ["a1_q1", "a1_q2", "a1_q3", "a2_q1", "a2_q2", "a2_q3"]
    lines = [",".join(["t"] + names + [f"tau_{a}" for a in arms])]
    for k, t in enumerate(solution.t):
        q, v = platform.full_state(t, solution.y[:, k])
        a = platform.accelerations(t, q, v)
        tau = pin.rnea(platform.model, platform.data, q, v, a)[6:]
        values = [t] + list(solution.y[:6, k]) + list(tau)
        lines.append(",".join(repr(float(x)) for x in values))
    target = ROOT / "tests" / "golden" / "two_puma_paper.csv"
    target.write_text("\n".join(lines) + "\n")
    print(f"equilibrium: z = {z:.12f}, roll = {roll:.3e}, pitch = {pitch:.12f}")
    print(f"wrote {target.relative_to(ROOT)}: {len(solution.t)} samples, {solution.nfev} evaluations")


if __name__ == "__main__":
    main()
