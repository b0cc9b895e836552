"""Checks the Python package of a model (built from its generated crate by tests/bindings.rs)
against the committed Pinocchio golden data and against Pinocchio's own Python bindings, and
checks that bad input is refused with a clear exception. Prints one line per check and exits
non-zero on the first that fails.

    python check_python.py MODEL      # two_puma, panda_platform: the package `import MODEL`"""

import copy
import importlib
import json
import pathlib
import pickle
import sys
import tomllib

import numpy as np
import pinocchio as pin

NAME = sys.argv[1] if len(sys.argv) > 1 else "two_puma"
model_package = importlib.import_module(NAME)

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "reference"))
import make_golden  # noqa: E402  (the reference's own model in Pinocchio)

TOLERANCE = 1e-12


def relative(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def agree(what, ours, reference):
    deviation = relative(ours, reference)
    print(f"{what}: {deviation:.1e}")
    if not deviation < TOLERANCE:
        sys.exit(f"{what} deviates by {deviation:.1e}")


def same(what, ours, reference):
    if not np.array_equal(ours, reference):
        sys.exit(f"{what}: not the numbers of the contiguous array ({relative(ours, reference):.1e})")
    print(f"{what}: identical")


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
    golden = json.loads((ROOT / "tests" / "golden" / f"{NAME}.json").read_text())
    states = golden["states"]
    q = np.array([s["q"] for s in states])
    qd = np.array([s["qd"] for s in states])
    road = np.array([s["road"] for s in states])
    road_rate = np.array([s["road_rate"] for s in states])
    n = model_package.DOF
    assert q.shape[1] == n and len(model_package.COORDINATES) == n

    # One state at a time, and all of them in one batched call, against the golden data.
    one = np.array([model_package.mass_matrix(x) for x in q])
    agree("mass_matrix, per call, against the golden data", one, [s["mass_matrix"] for s in states])
    h, c, g = model_package.dynamics_terms(q, qd, road, road_rate)
    agree("dynamics_terms H, batched", h, [s["mass_matrix"] for s in states])
    agree("dynamics_terms C, batched", c, [s["velocity_terms"] for s in states])
    agree("dynamics_terms G, batched", g, [s["gravity_terms"] for s in states])
    tau = np.array([s["tau"] for s in states])
    agree("forward_dynamics, batched", model_package.forward_dynamics(q, qd, tau, road, road_rate),
          [s["forward_dynamics"] for s in states])
    qdd = np.array([s["qdd"] for s in states])
    agree("inverse_dynamics, batched", model_package.inverse_dynamics(q, qd, qdd, road, road_rate),
          [s["inverse_dynamics"] for s in states])
    energies = model_package.kinetic_energy(q, qd)
    agree("kinetic_energy, batched", energies, [s["kinetic_energy"] for s in states])
    assert isinstance(model_package.kinetic_energy(q[0], qd[0]), float)

    # Against Pinocchio's Python bindings directly: crba, nonLinearEffects and the generalized
    # gravity on the reference's own model (mimic joints through its coupling, the springs and
    # dampers from their definitions), and the frames' placements.
    spec = tomllib.loads((ROOT / "models" / f"{NAME}.toml").read_text())
    model, base, corners, frames, coupling = make_golden.build(spec)
    data = model.createData()
    worst_h = worst_cg = worst_frames = 0.0
    for k in range(len(states)):
        pin_h, pin_c, pin_g = make_golden.evaluate(model, data, coupling, base, corners,
                                                  q[k], qd[k], road[k], road_rate[k])[:3]
        worst_h = max(worst_h, relative(h[k], pin_h))
        worst_cg = max(worst_cg, relative(c[k] + g[k], pin_c + pin_g))
    positions, rotations = model_package.frame_poses(q)
    for k in range(len(states)):
        pin.framesForwardKinematics(model, data, coupling.full_q(q[k]))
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
    p = model_package.Params()
    mass = next(name for name in model_package.Params.names() if name.endswith("_mass") and not name.startswith("platform"))
    assert set(p.to_dict()) == set(model_package.Params.names())
    heavier = model_package.Params(**{mass: getattr(p, mass) + 10.0})
    assert model_package.Params.from_dict(heavier.to_dict()).to_dict()[mass] == getattr(p, mass) + 10.0
    difference = model_package.mass_matrix(q[0], params=heavier) - model_package.mass_matrix(q[0])
    assert np.abs(difference).max() > 1e-3, f"a heavier {mass} weighs more"
    print(f"Params: attributes, to_dict/from_dict, a changed `{mass}` changes H")
    # Params as a scientist uses them: compared, copied, pickled (to send to a worker), listed.
    assert model_package.Params() == p and heavier != p and p != "not a Params"
    for copied in [copy.copy(heavier), copy.deepcopy(heavier), pickle.loads(pickle.dumps(heavier))]:
        assert copied == heavier and copied is not heavier
        setattr(copied, mass, 1.0)
        assert getattr(heavier, mass) == getattr(p, mass) + 10.0, "a copy is its own"
    refused("hashing a mutable Params", TypeError, lambda: hash(p), "unhashable")
    assert {"to_dict", "from_dict", "names", mass} <= set(dir(p))
    # The model file's rules for values: a negative mass or damping is refused, as in the file.
    refused("a negative mass", ValueError, lambda: model_package.Params(**{mass: -1.0}),
            f"`{mass}` must be positive, got -1")
    damping = next((name for name in model_package.Params.names() if name.endswith("_damping")), None)
    if damping:
        refused("a negative damping", ValueError, lambda: setattr(p, damping, -5.0),
                f"`{damping}` must not be negative")
    assert model_package.__version__ == "0.1.0"
    doc = model_package.mass_matrix.__doc__
    assert f"returns h: ({n}, {n})" in doc and "SI units" in doc, doc
    print("Params: ==, copy, deepcopy, pickle, dir, the model file's value rules; __version__, docstrings")

    # Bad input: clear exceptions naming the argument and the shape expected.
    refused("a state one number short", ValueError, lambda: model_package.mass_matrix(np.zeros(n - 1)),
            f"`q` must be a real array of shape ({n},) or (M, {n}), got shape [{n - 1}]")
    refused("NaN", ValueError, lambda: model_package.mass_matrix(np.full(n, np.nan)),
            "`q` holds NaN at index 0")
    poisoned = q.copy()
    poisoned[3, 5] = np.inf
    refused("an infinity in a batch", ValueError, lambda: model_package.mass_matrix(poisoned),
            "`q` holds inf at row 3, column 5")
    refused("complex numbers", TypeError, lambda: model_package.mass_matrix(np.zeros(n, dtype=complex)),
            "`q` must be a real array")
    refused("batches of two sizes", ValueError,
            lambda: model_package.velocity_terms(np.zeros((3, n)), np.zeros((4, n))), "a batch has one count")
    refused("an unknown parameter", AttributeError, lambda: model_package.Params(no_such_mass=1.0),
            "Params has no field `no_such_mass`")
    # The Euler singularity: the margin as the model defines it, and NaN from the forward
    # dynamics where H loses rank, finite numbers elsewhere in the same batch.
    margins = model_package.euler_singularity_margin(q)
    assert margins.shape == (len(q),) and isinstance(model_package.euler_singularity_margin(q[0]), float)
    if NAME == "two_puma":  # a Tait-Bryan sequence, roll (q[4]) in the middle
        agree("euler_singularity_margin = |cos(roll)|", margins, np.abs(np.cos(q[:, 4])))
    singular = q[:3].copy()
    singular[1, 4] = np.pi / 2
    qdd = model_package.forward_dynamics(singular, qd[:3], tau[:3], road[:3], road_rate[:3])
    assert np.isnan(qdd[1]).all() and np.isfinite(qdd[[0, 2]]).all(), qdd
    print("forward_dynamics at roll = pi/2: NaN in that state's row, finite in the others")

    # Arrays laid out as numpy lays them out, not only as the bindings read them in place: the
    # same numbers, bit for bit.
    one_state, batch = model_package.mass_matrix(q[0]), model_package.mass_matrix(q)
    unaligned = np.frombuffer(b"\0" + q.tobytes(), dtype=np.float64, offset=1).reshape(q.shape)
    assert not unaligned.flags.aligned
    same("an unaligned batch (np.frombuffer, offset=1)", model_package.mass_matrix(unaligned), batch)
    same("an unaligned state", model_package.mass_matrix(unaligned[0]), one_state)
    record = np.zeros(len(q), dtype=[("flag", "u1"), ("q", "f8", (n,))])
    record["q"] = q
    assert not record["q"].flags.aligned
    same("a field of a structured array", model_package.mass_matrix(record["q"]), batch)
    same("a Fortran-ordered batch", model_package.mass_matrix(np.asfortranarray(q)), batch)
    same("a reversed batch", model_package.mass_matrix(q[::-1]), batch[::-1])
    same("every other coordinate's column of a wider array",
         model_package.mass_matrix(np.repeat(q, 2, axis=1)[:, ::2]), batch)
    # numpy's broadcasting: one row, or a broadcast view, is shared by every state of a batch.
    terms = model_package.velocity_terms(np.repeat(q[:1], len(q), axis=0), qd)
    same("a batch of one against a batch of M", model_package.velocity_terms(q[:1], qd), terms)
    same("np.broadcast_to(q, (M, n))",
         model_package.velocity_terms(np.broadcast_to(q[0], q.shape), qd), terms)
    # Inputs and outputs too large for memory are MemoryError, not a crash: a broadcast batch of
    # 1e10 states is read in place, its H would take 11.5 TB; a broadcast of one number must be
    # copied to be read, and numpy refuses the copy.
    refused("a broadcast batch of 1e10 states", MemoryError,
            lambda: model_package.mass_matrix(np.broadcast_to(q[0], (10**10, n))), "")
    refused("a copy of 1e10 states", MemoryError,
            lambda: model_package.mass_matrix(np.broadcast_to(np.float64(0.1), (10**10, n))), "")
    # out=: the caller's arrays written and returned, for every kind of output.
    h_out = np.full((len(q), n, n), 7.0)
    assert model_package.mass_matrix(q, out=h_out) is h_out
    same("mass_matrix(q, out=h)", h_out, batch)
    one_out = np.empty((n, n))
    same("mass_matrix(q[0], out=h)", model_package.mass_matrix(q[0], out=one_out), one_state)
    terms_out = (np.empty((len(q), n, n)), np.empty((len(q), n)), np.empty((len(q), n)))
    returned = model_package.dynamics_terms(q, qd, road, road_rate, out=terms_out)
    assert all(a is b for a, b in zip(returned, terms_out))
    same("dynamics_terms(..., out=(h, c, g))", terms_out[1], c)
    energy_out = np.empty(len(q))
    same("kinetic_energy(q, qd, out=e)", model_package.kinetic_energy(q, qd, out=energy_out), energies)
    refused("out= of the wrong shape", ValueError, lambda: model_package.mass_matrix(q, out=np.empty((len(q), n))),
            f"`out` for h must be a writeable, C-contiguous float64 array of shape [{len(q)}, {n}, {n}]")
    refused("out= of float32", TypeError, lambda: model_package.mass_matrix(q[0], out=np.empty((n, n), np.float32)),
            "`out` for h must be a writeable, C-contiguous float64 array")
    refused("out= not contiguous", ValueError, lambda: model_package.mass_matrix(q[0], out=np.empty((n, 2 * n))[:, ::2]),
            "not C-contiguous")
    refused("out= of one array for three outputs", TypeError,
            lambda: model_package.dynamics_terms(q, qd, out=h_out), "`out` must be a tuple of 3 arrays")
    # An output on memory an input is read from, or two outputs on one array: refused, not a
    # result computed from numbers it has overwritten.
    buffer = np.zeros(len(q) * n * n + len(q) * n)
    h_view = buffer[: len(q) * n * n].reshape(len(q), n, n)
    q_view = buffer[len(q) * n * n - 5:][: len(q) * n].reshape(len(q), n)
    q_view[:] = q
    refused("out= on memory an input is read from", ValueError,
            lambda: model_package.mass_matrix(q_view, out=h_view), "sharing memory with an input")
    shared = np.empty((len(q), n))
    refused("two outputs on one array", ValueError,
            lambda: model_package.dynamics_terms(q, qd, out=(terms_out[0], shared, shared)),
            "sharing memory with an input or another output")
    # Integers and lists are real numbers too.
    agree("a list of integers", model_package.mass_matrix([0] * n), model_package.mass_matrix(np.zeros(n)))
    print("all checks passed")


if __name__ == "__main__":
    main()
