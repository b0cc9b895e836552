"""Times two_puma's Python package against Pinocchio's Python bindings on the same model and
states (run by `cargo xtask bench`, which builds and installs the package first).

Per call: `two_puma.dynamics_terms(q, qd, road, road_rate)` (H, C and G) against
`pin.crba` + `pin.nonLinearEffects`. Batched: the same over 10 000 states in one call, against a
Python loop over Pinocchio. Each figure is the median of repeated timings; prints
"name nanoseconds-per-state" lines."""

import pathlib
import statistics
import sys
import time
import tomllib

import numpy as np
import pinocchio as pin

import two_puma

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "reference"))
import make_golden  # noqa: E402


def median_ns(call, per, repetitions=15):
    call()
    times = []
    for _ in range(repetitions):
        start = time.perf_counter_ns()
        call()
        times.append((time.perf_counter_ns() - start) / per)
    return statistics.median(times)


def main():
    spec = tomllib.loads((ROOT / "models" / "two_puma.toml").read_text())
    model = make_golden.build(spec)[0]
    data = model.createData()
    rng = np.random.default_rng(7)
    m = 10_000
    q = rng.uniform(-0.5, 0.5, (m, two_puma.DOF))
    q[:, 2] += 0.55
    qd = rng.uniform(-1.0, 1.0, (m, two_puma.DOF))
    road = np.zeros(two_puma.CORNERS)
    calls = 2000

    def ours_per_call():
        for k in range(calls):
            two_puma.dynamics_terms(q[k], qd[k], road, road)

    def pin_per_call():
        for k in range(calls):
            pin.crba(model, data, q[k])
            pin.nonLinearEffects(model, data, q[k], qd[k])

    def ours_batched():
        two_puma.dynamics_terms(q, qd, road, road)

    def pin_loop():
        for k in range(m):
            pin.crba(model, data, q[k])
            pin.nonLinearEffects(model, data, q[k], qd[k])

    print(f"python_dynamics_terms {median_ns(ours_per_call, calls):.1f}")
    print(f"python_pin_crba_nle {median_ns(pin_per_call, calls):.1f}")
    print(f"python_dynamics_terms_batched {median_ns(ours_batched, m, 7):.1f}")
    print(f"python_pin_loop {median_ns(pin_loop, m, 5):.1f}")


if __name__ == "__main__":
    main()
