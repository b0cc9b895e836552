"""Checks the Python package of two_puma (built from its generated crate by tests/bindings.rs)
against the committed Pinocchio golden data and against Pinocchio's own Python bindings, and
checks that bad input is refused with a clear exception. Prints one line per check and exits
non-zero on the first that fails."""

import json
import pathlib
import sys
import tomllib

import numpy as np
import pinocchio as pin

import two_puma

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "reference"))
import make_golden  # noqa: E402  (the reference's own model of two_puma in Pinocchio)

TOLERANCE = 1e-12


def relative(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def agree(what, ours, reference):
    deviation = relative(ours, reference)
    print(f"{what}: {deviation:.1e}")
    if not deviation < TOLERANCE:
        sys.exit(f"{what} deviates by {deviation:.1e}")


def refused(what, exception, call, words):
    try:
        call()
    except exception as e:
        message = str(e)
        if words not in message:
            sys.exit(f"{what}: {exception.__name__} without `{words}`: {message}")
        print(f"{what}: {exception.__name__}: {message}")
        return
    sys.exit(f"{what}: accepted")


def main():
    golden = json.loads((ROOT / "tests" / "golden" / "two_puma.json").read_text())
    states = golden["states"]
    q = np.array([s["q"] for s in states])
    qd = np.array([s["qd"] for s in states])
    road = np.array([s["road"] for s in states])
    road_rate = np.array([s["road_rate"] for s in states])
    assert two_puma.DOF == q.shape[1] == 12 and two_puma.COORDINATES[6] == "a1_q1"

    # One state at a time, and all of them in one batched call, against the golden data.
    one = np.array([two_puma.mass_matrix(x) for x in q])
    agree("mass_matrix, per call, against the golden data", one, [s["mass_matrix"] for s in states])
    h, c, g = two_puma.dynamics_terms(q, qd, road, road_rate)
    agree("dynamics_terms H, batched", h, [s["mass_matrix"] for s in states])
    agree("dynamics_terms C, batched", c, [s["velocity_terms"] for s in states])
    agree("dynamics_terms G, batched", g, [s["gravity_terms"] for s in states])
    tau = np.array([s["tau"] for s in states])
    agree("forward_dynamics, batched", two_puma.forward_dynamics(q, qd, tau, road, road_rate),
          [s["forward_dynamics"] for s in states])
    qdd = np.array([s["qdd"] for s in states])
    agree("inverse_dynamics, batched", two_puma.inverse_dynamics(q, qd, qdd, road, road_rate),
          [s["inverse_dynamics"] for s in states])
    energies = two_puma.kinetic_energy(q, qd)
    agree("kinetic_energy, batched", energies, [s["kinetic_energy"] for s in states])
    assert isinstance(two_puma.kinetic_energy(q[0], qd[0]), float)

    # Against Pinocchio's Python bindings directly: crba, nonLinearEffects (with the springs
    # and dampers from their definitions, as the golden data has them), the frames.
    spec = tomllib.loads((ROOT / "models" / "two_puma.toml").read_text())
    model, base, corners, frames, coupling = make_golden.build(spec)
    data = model.createData()
    worst_h = worst_cg = worst_frames = 0.0
    for k in range(len(states)):
        pin_h = pin.crba(model, data, q[k])
        pin_h = np.triu(pin_h) + np.triu(pin_h, 1).T
        worst_h = max(worst_h, relative(h[k], pin_h))
        nle = pin.nonLinearEffects(model, data, q[k], qd[k])
        springs = make_golden.suspension(model, data, corners, q[k], qd[k], road[k], road_rate[k])
        worst_cg = max(worst_cg, relative(c[k] + g[k], nle + springs[0]))
    positions, rotations = two_puma.frame_poses(q)
    for k in range(len(states)):
        pin.framesForwardKinematics(model, data, q[k])
        for f, fid in enumerate(frames):
            placement = data.oMf[fid]
            worst_frames = max(worst_frames, relative(positions[k, f], placement.translation))
            worst_frames = max(worst_frames, relative(rotations[k, f], placement.rotation))
    for what, deviation in [("pin.crba", worst_h), ("pin.nonLinearEffects + springs", worst_cg),
                            ("pin frames (oMf)", worst_frames)]:
        print(f"against {what}: {deviation:.1e}")
        if not deviation < TOLERANCE:
            sys.exit(f"against {what}: {deviation:.1e}")

    # Params: attributes, dictionaries, and a changed value changes the dynamics.
    p = two_puma.Params()
    assert p.a1_q3_mass == 50.0 and set(p.to_dict()) == set(two_puma.Params.names())
    heavier = two_puma.Params(a1_q3_mass=60.0)
    assert two_puma.Params.from_dict(heavier.to_dict()).a1_q3_mass == 60.0
    difference = two_puma.mass_matrix(q[0], params=heavier) - two_puma.mass_matrix(q[0])
    assert np.abs(difference).max() > 1.0, "a heavier forearm weighs more"
    print("Params: attributes, to_dict/from_dict, a changed mass changes H")

    # Bad input: clear exceptions naming the argument and the shape expected.
    refused("a state of 11 numbers", ValueError, lambda: two_puma.mass_matrix(np.zeros(11)),
            "`q` must be a real array of shape (12,) or (M, 12), got shape [11]")
    refused("NaN", ValueError, lambda: two_puma.mass_matrix(np.full(12, np.nan)),
            "`q` holds NaN at flat index 0")
    refused("complex numbers", TypeError, lambda: two_puma.mass_matrix(np.zeros(12, dtype=complex)),
            "`q` must be a real array")
    refused("batches of two sizes", ValueError,
            lambda: two_puma.velocity_terms(np.zeros((3, 12)), np.zeros((4, 12))), "a batch has one count")
    refused("an unknown parameter", AttributeError, lambda: two_puma.Params(a1_q9_mass=1.0),
            "Params has no field `a1_q9_mass`")
    # Integers and lists are real numbers too.
    agree("a list of integers", two_puma.mass_matrix([0] * 12), two_puma.mass_matrix(np.zeros(12)))
    print("all checks passed")


if __name__ == "__main__":
    main()
