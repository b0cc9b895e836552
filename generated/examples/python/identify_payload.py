"""Identifies a payload on two_puma from a simulated, noisy trajectory, as a user of the Python
package would: the base regressor and numpy's least squares.

The "real" robot carries 5 kg at arm 1's tool (its forearm: 55 kg, centre of mass moved out to
0.545 m). It rides on flat ground while both arms follow exciting trajectories (a PD law on the
model as it was before the payload). The measured joint torques carry noise of 2 N m. From the
stacked base regressor `Y_base(q, qd, qdd)` and the torques (the platform's rows, which no force
drives, included as zeros), least squares gives the base parameters; those that the payload
changed are printed against their true values, and the torque fit is plotted.

    pip install <crate>/python matplotlib     # the crate of `cargo xtask gen models/two_puma.toml --crate DIR`
    python generated/examples/python/identify_payload.py [figure.png]
"""

import sys

import numpy as np

import two_puma

DT, STEPS = 0.002, 2000


def reference(t):
    """Two sines per arm joint, for excitation."""
    w = np.array([1.3, 2.1, 2.9, 1.7, 2.5, 3.3])
    a = np.array([0.6, 0.4, 0.5, 0.6, 0.4, 0.5])
    q = np.zeros(12)
    qd = np.zeros(12)
    q[6:] = a * np.sin(w * t) + 0.3 * a * np.sin(2.7 * w * t)
    qd[6:] = a * w * np.cos(w * t) + 0.81 * a * w * np.cos(2.7 * w * t)
    return q, qd


def torques(q, qd, t, nominal):
    """A PD law with the nominal model's gravity compensation on the arm joints."""
    q_ref, qd_ref = reference(t)
    tau = two_puma.gravity_terms(q, params=nominal) + 2000.0 * (q_ref - q) + 200.0 * (qd_ref - qd)
    tau[:6] = 0.0
    return tau


def simulate(real, nominal):
    q = np.zeros(12)
    q[2] = 0.554
    qd = np.zeros(12)
    rows = []
    for k in range(STEPS):
        t = k * DT
        tau = torques(q, qd, t, nominal)

        def f(x, v):
            return v, two_puma.forward_dynamics(x, v, tau, params=real)

        k1 = f(q, qd)
        k2 = f(q + 0.5 * DT * k1[0], qd + 0.5 * DT * k1[1])
        k3 = f(q + 0.5 * DT * k2[0], qd + 0.5 * DT * k2[1])
        k4 = f(q + DT * k3[0], qd + DT * k3[1])
        rows.append((q.copy(), qd.copy(), k1[1], tau))
        q = q + DT / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        qd = qd + DT / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    return [np.array(column) for column in zip(*rows)]


def main():
    nominal = two_puma.Params()
    real = two_puma.Params(a1_q3_mass=55.0, a1_q3_com_x=(50.0 * 0.5 + 5.0 * 1.0) / 55.0)
    q, qd, qdd, tau = simulate(real, nominal)
    rng = np.random.default_rng(3)
    measured = tau + np.where(np.arange(12) >= 6, rng.normal(0.0, 2.0, tau.shape), 0.0)
    # One call for every sample: (M, 12, BASE_PARAMETERS).
    y = two_puma.base_regressor(q, qd, qdd)
    estimate, *_ = np.linalg.lstsq(y.reshape(-1, y.shape[2]), measured.reshape(-1), rcond=None)
    truth = two_puma.base_parameters(params=real)
    before = two_puma.base_parameters(params=nominal)
    print(f"{len(q)} samples, {y.shape[2]} base parameters, noise 2 N m")
    for b, name in enumerate(two_puma.BASE_PARAMETER_COMBINATIONS):
        if abs(truth[b] - before[b]) > 1e-9:
            print(f"  {name:<60} true {truth[b]:9.4f}  identified {estimate[b]:9.4f}  (model before {before[b]:9.4f})")
    predicted = np.einsum("mij,j->mi", y, estimate)
    rms = np.sqrt(np.mean((predicted[:, 6:] - tau[:, 6:]) ** 2))
    print(f"torques predicted by the identified model: RMS error {rms:.3f} N m against the noiseless ones")
    # The fit is far below the noise: least squares over 2000 samples averages it out.
    if not rms < 0.5:
        sys.exit(f"the identified model misses the torques by {rms:.3f} N m RMS")
    if len(sys.argv) > 1:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        t = np.arange(len(q)) * DT
        fig, ax = plt.subplots(figsize=(8, 3.5))
        ax.plot(t, measured[:, 7], ".", ms=2, color="0.6", label="measured (noisy)")
        ax.plot(t, predicted[:, 7], color="C0", label="identified model")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("a1_q2 torque (N m)")
        ax.legend()
        fig.tight_layout()
        fig.savefig(sys.argv[1], dpi=120)
        print(f"wrote {sys.argv[1]}")


if __name__ == "__main__":
    main()
