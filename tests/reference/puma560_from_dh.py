#!/usr/bin/env python3
"""The PUMA 560 of models/two_puma6.toml, from its standard Denavit-Hartenberg parameters.

Source: Armstrong, Khatib and Burdick (1986), "The explicit dynamic model and inertial parameters
of the PUMA 560 arm", as the Robotics Toolbox ships it (roboticstoolbox-python, models.DH.Puma560:
kinematics, link masses, centres of mass and inertias; d1 = 0.67183 m, the shoulder's height above
the floor). Motor inertias, gear ratios and friction are not used (no armature in the model yet).

Reading: a standard DH link is T_k = Rz(q_k) Tz(d_k) Tx(a_k) Rx(alpha_k), its inertial values in
frame k (after T_k). Our joint frames turn first and carry the constant part to the next joint, so
joint k has axis z, origin (a_{k-1}, 0, d_{k-1}) and origin_rpy (alpha_{k-1}, 0, 0) (zero for
k = 1), and link k's centre of mass and inertia are moved back through Tz(d_k) Tx(a_k) Rx(alpha_k):
com = (a_k, 0, d_k) + Rx(alpha_k) r_k, I = Rx(alpha_k) I_k Rx(alpha_k)^T. The flange (DH frame 6)
is link 6's frame, as a6 = d6 = alpha6 = 0.

Prints the six [[arm.joint]] tables. With --check (needs roboticstoolbox-python and pin), compares
the mass matrix and gravity torques of that reading, built in Pinocchio, with the Toolbox's own
(inertia, gravload) at random configurations.
"""

import sys

import numpy as np

# a, d, alpha, mass, r (frame k), diagonal inertia about the CM (frame k)
LINKS = [
    (0.0, 0.67183, np.pi / 2, 0.0, (0.0, 0.0, 0.0), (0.0, 0.35, 0.0)),
    (0.4318, 0.0, 0.0, 17.4, (-0.3638, 0.006, 0.2275), (0.13, 0.524, 0.539)),
    (0.0203, 0.15005, -np.pi / 2, 4.8, (-0.0203, -0.0141, 0.070), (0.066, 0.086, 0.0125)),
    (0.0, 0.4318, np.pi / 2, 0.82, (0.0, 0.019, 0.0), (1.8e-3, 1.3e-3, 1.8e-3)),
    (0.0, 0.0, -np.pi / 2, 0.34, (0.0, 0.0, 0.0), (0.3e-3, 0.4e-3, 0.3e-3)),
    (0.0, 0.0, 0.0, 0.09, (0.0, 0.0, 0.032), (0.15e-3, 0.15e-3, 0.04e-3)),
]


def rx(angle):
    # Exact for the quarter turns of the DH table, so that the inertias are exact permutations.
    c, s = (round(float(x)) if abs(abs(x) - round(abs(x))) < 1e-15 else float(x) for x in (np.cos(angle), np.sin(angle)))
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def clean(x):
    """Exact zeros for the round-off of cos(pi/2)."""
    return 0.0 if abs(x) < 1e-15 else float(x)


def joints():
    out = []
    for k, (a, d, alpha, m, r, inertia) in enumerate(LINKS):
        previous = LINKS[k - 1] if k > 0 else (0.0, 0.0, 0.0)
        R = rx(alpha)
        com = np.array([a, 0.0, d]) + R @ np.asarray(r)
        I = R @ np.diag(inertia) @ R.T
        out.append({
            "name": f"q{k + 1}",
            "origin": [previous[0], 0.0, previous[1]],
            "origin_rpy": [previous[2], 0.0, 0.0],
            "mass": m,
            "com": [clean(x) for x in com],
            "inertia": [[clean(x) for x in row] for row in I],
        })
    return out


def toml(joint):
    f = lambda v: "[" + ", ".join(repr(float(x)) for x in v) + "]"
    inertia = "[" + ", ".join(f(row) for row in joint["inertia"]) + "]"
    return (
        f"[[arm.joint]]\nname = \"{joint['name']}\"\nkind = \"revolute\"\naxis = [0.0, 0.0, 1.0]\n"
        f"origin = {f(joint['origin'])}\norigin_rpy = {f(joint['origin_rpy'])}\n"
        f"link = {{ mass = {joint['mass']!r}, com = {f(joint['com'])}, inertia = {inertia} }}\n"
    )


def check():
    import pinocchio as pin
    import roboticstoolbox as rtb

    puma = rtb.models.DH.Puma560()
    # The Toolbox's inertia() adds the motors' reflected inertia Jm G^2 on the diagonal: not part
    # of our model (yet), so compared without.
    for link in puma.links:
        link.Jm = 0.0
    model = pin.Model()
    model.gravity.linear = np.array([0.0, 0.0, -9.81])
    parent, placement = 0, pin.SE3.Identity()
    for j in joints():
        placement = placement * pin.SE3(pin.rpy.rpyToMatrix(*j["origin_rpy"]), np.asarray(j["origin"]))
        parent = model.addJoint(parent, pin.JointModelRZ(), placement, j["name"])
        model.appendBodyToJoint(parent, pin.Inertia(j["mass"], np.asarray(j["com"]), np.asarray(j["inertia"])), pin.SE3.Identity())
        placement = pin.SE3.Identity()
    data = model.createData()
    rng = np.random.default_rng(560)
    worst = 0.0
    for _ in range(20):
        q = rng.uniform(-np.pi, np.pi, 6)
        H = pin.crba(model, data, q)
        H = np.triu(H) + np.triu(H, 1).T
        G = pin.computeGeneralizedGravity(model, data, q)
        worst = max(worst, np.abs(H - puma.inertia(q)).max(), np.abs(G - puma.gravload(q, gravity=[0.0, 0.0, -9.81])).max())
    print(f"largest difference from the Robotics Toolbox over 20 configurations: {worst:.1e}")
    return worst < 1e-9


if __name__ == "__main__":
    if "--check" in sys.argv:
        sys.exit(0 if check() else 1)
    print("\n".join(toml(j) for j in joints()))
