#!/usr/bin/env python3
"""Reference of the paper's scenario with unilateral wheels, made without our code.

The scenario is simulate_paper.py's (docs/paper-system.md, "The verification scenario") with every corner's
force max(0, K delta + C delta'), the paper's spring-damper where it pushes and nothing where it
would pull (models/two_puma.unilateral.toml). The rigid-body terms are Pinocchio's, the springs
and dampers simulate_paper.Platform's; each wheel is on the road or off it, and scipy's solve_ivp
(DOP853, rtol = atol = 1e-12) integrates with the modes fixed between events: the event of a
wheel on the road is its load falling through zero, of a wheel off the road its load rising
through zero, located by scipy on its dense output; the integration restarts there with that
wheel's mode flipped.

Run from the workspace root (see make_golden.py for the environment):
    .venv/bin/python tests/reference/simulate_unilateral.py
It writes tests/golden/two_puma_unilateral.csv (the samples) and
tests/golden/two_puma_unilateral_events.csv (every lift-off and landing).
"""

import pathlib
import sys

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from make_golden import ROOT  # noqa: E402
from simulate_paper import DURATION, INTERVAL, SPEED, Platform, arm_motion, road  # noqa: E402

NAMES = ["x", "y", "z", "yaw", "roll", "pitch"]
CORNERS = ["front_left", "front_right", "rear_left", "rear_right"]


class Unilateral(Platform):
    def loads(self, q, v, h, hd):
        """Each corner's spring-damper load K delta + C delta' and the vertical row of its point."""
        pin.forwardKinematics(self.model, self.data, q, v)
        pin.updateFramePlacements(self.model, self.data)
        out, rows = [], []
        for i, (fid, corner) in enumerate(self.corners):
            jz = pin.computeFrameJacobian(self.model, self.data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[2]
            z = self.data.oMf[fid].translation[2]
            deflection = corner["free_length"] - (z - h[i])
            rate = -(jz @ v - hd[i])
            out.append(corner["stiffness"] * deflection + corner["damping"] * rate)
            rows.append(jz)
        return np.array(out), rows

    def accelerations_in(self, touching, t, q, v):
        h, hd = road(t)
        _, _, a_arm = arm_motion(t)
        H = pin.crba(self.model, self.data, q)
        H = np.triu(H) + np.triu(H, 1).T
        loads, rows = self.loads(q, v, h, hd)
        force = sum(loads[i] * rows[i] for i in range(4) if touching[i])
        rhs = force - pin.nonLinearEffects(self.model, self.data, q, v)
        a_free = np.linalg.solve(H[:6, :6], rhs[:6] - H[:6, 6:] @ a_arm)
        return np.concatenate([a_free, a_arm])

    def corner_load(self, t, y, i):
        q, v = self.full_state(t, y)
        h, hd = road(t)
        return self.loads(q, v, h, hd)[0][i]


def main():
    platform = Unilateral()
    z, roll, pitch = platform.equilibrium()
    y = np.array([0.0, 0.0, z, 0.0, roll, pitch, SPEED, 0, 0, 0, 0, 0], dtype=float)
    times = np.round(np.arange(0.0, DURATION + INTERVAL / 2, INTERVAL), 10)
    touching = [platform.corner_load(0.0, y, i) > 0.0 for i in range(4)]
    t = 0.0
    samples, events = {}, []
    while True:
        def rhs(t, y):
            q, v = platform.full_state(t, y)
            return np.concatenate([v[:6], platform.accelerations_in(touching, t, q, v)[:6]])

        def make_event(i):
            def event(t, y):
                return platform.corner_load(t, y, i)

            event.terminal = True
            # On the road: the load falls through zero; off it: it rises through zero.
            event.direction = -1 if touching[i] else 1
            return event

        wanted = times[(times > t) & (times <= DURATION)]
        solution = solve_ivp(rhs, (t, DURATION), y, method="DOP853", t_eval=wanted, rtol=1e-12, atol=1e-12,
                             events=[make_event(i) for i in range(4)])
        assert solution.status >= 0, solution.message
        for k, tk in enumerate(solution.t):
            samples[round(float(tk), 10)] = solution.y[:6, k]
        if solution.status == 0:
            break
        hits = [(e[0], i, ys[0]) for i, (e, ys) in enumerate(zip(solution.t_events, solution.y_events)) if len(e)]
        t, corner, y = min(hits)
        touching[corner] = not touching[corner]
        events.append((t, CORNERS[corner], "touch_down" if touching[corner] else "lift_off"))
    samples[0.0] = np.array([0.0, 0.0, z, 0.0, roll, pitch])
    lines = [",".join(["t"] + NAMES)]
    for tk in times:
        lines.append(",".join(repr(float(x)) for x in [tk] + list(samples[round(float(tk), 10)])))
    target = ROOT / "tests" / "golden" / "two_puma_unilateral.csv"
    target.write_text("\n".join(lines) + "\n")
    event_lines = ["t,corner,change"] + [f"{float(te)!r},{c},{what}" for te, c, what in events]
    (ROOT / "tests" / "golden" / "two_puma_unilateral_events.csv").write_text("\n".join(event_lines) + "\n")
    print(f"wrote {target.relative_to(ROOT)}: {len(times)} samples, {len(events)} events")


if __name__ == "__main__":
    main()
