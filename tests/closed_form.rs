//! Models with textbook dynamics: the generated H, C, G against the closed forms, with the
//! parameters varied away from the model file's values to show `Params` is honoured.

use generated::models::{cart_pole, double_pendulum, geared_pendulum, pendulum, torso_tree};
use verification::{Rng, relative_deviation};

const STATES: usize = 50;
const TOLERANCE: f64 = 1e-12;

fn close(got: &[f64], want: &[f64], what: &str) {
    let d = relative_deviation(got, want);
    assert!(
        d < TOLERANCE,
        "{what}: got {got:?}, want {want:?} (deviation {d:e})"
    );
}

/// Rotation about y by q moves the CM at (lc, 0, 0) to height -lc sin q, so with gravity g_z
/// along z: H = m lc² + I_yy, C = 0, G = m g_z lc cos q.
#[test]
fn pendulum_matches_its_closed_form() {
    let mut rng = Rng::new(10);
    for _ in 0..STATES {
        let p = pendulum::Params {
            arm_q_mass: rng.uniform(0.5, 3.0),
            arm_q_com_x: rng.uniform(0.1, 1.0),
            arm_q_inertia_yy: rng.uniform(0.01, 0.2),
            ..pendulum::Params::default()
        };
        let [q, qd]: [f64; 2] = rng.array(-3.0, 3.0);
        let (m, lc, g) = (p.arm_q_mass, p.arm_q_com_x, p.gravity_z);
        let mut h = [[0.0; 1]; 1];
        pendulum::mass_matrix(&p, &[q], &mut h);
        close(&h[0], &[m * lc * lc + p.arm_q_inertia_yy], "H");
        let mut c = [1.0];
        pendulum::velocity_terms(&p, &[q], &[qd], &[], &mut c);
        assert_eq!(c, [0.0]);
        let mut gt = [0.0];
        pendulum::gravity_terms(&p, &[q], &[], &mut gt);
        close(&gt, &[m * g * lc * q.cos()], "G");
    }
}

/// The pendulum behind a gear: the rotor adds its reflected inertia `a` to H, the bearing and
/// gear their viscous `d qd` and Coulomb `f tanh(qd / v_s)` (v_s = 0.05 rad/s in the model file) to C.
#[test]
fn geared_pendulum_matches_its_closed_form() {
    let mut rng = Rng::new(12);
    for _ in 0..STATES {
        let p = geared_pendulum::Params {
            arm_q_mass: rng.uniform(0.5, 3.0),
            arm_q_armature: rng.uniform(0.0, 0.2),
            arm_q_damping: rng.uniform(0.0, 0.1),
            arm_q_friction: rng.uniform(0.0, 1.0),
            ..geared_pendulum::Params::default()
        };
        let [q, qd]: [f64; 2] = rng.array(-3.0, 3.0);
        let (m, lc, g) = (p.arm_q_mass, p.arm_q_com_x, p.gravity_z);
        let mut h = [[0.0; 1]; 1];
        geared_pendulum::mass_matrix(&p, &[q], &mut h);
        close(
            &h[0],
            &[m * lc * lc + p.arm_q_inertia_yy + p.arm_q_armature],
            "H",
        );
        let mut c = [0.0];
        geared_pendulum::velocity_terms(&p, &[q], &[qd], &[], &mut c);
        let friction = p.arm_q_damping * qd + p.arm_q_friction * (qd / 0.05).tanh();
        close(&c, &[friction], "C");
        let mut gt = [0.0];
        geared_pendulum::gravity_terms(&p, &[q], &[], &mut gt);
        close(&gt, &[m * g * lc * q.cos()], "G");
        // The rotor's kinetic energy and the bearing's dissipation.
        let t = geared_pendulum::kinetic_energy(&p, &[q], &[qd]);
        let rigid = 0.5 * (m * lc * lc + p.arm_q_inertia_yy) * qd * qd;
        close(&[t], &[rigid + 0.5 * p.arm_q_armature * qd * qd], "T");
        let d = geared_pendulum::dissipation(&p, &[q], &[qd], &[]);
        close(&[d], &[0.5 * p.arm_q_damping * qd * qd], "D");
    }
}

/// The planar double pendulum of every robotics textbook, with relative joint angles.
#[test]
fn double_pendulum_matches_its_closed_form() {
    let mut rng = Rng::new(11);
    for _ in 0..STATES {
        let p = double_pendulum::Params {
            arm_q1_mass: rng.uniform(0.5, 3.0),
            arm_q1_com_x: rng.uniform(0.1, 1.0),
            arm_q1_inertia_yy: rng.uniform(0.01, 0.2),
            arm_q2_origin_x: rng.uniform(0.5, 1.5),
            arm_q2_mass: rng.uniform(0.5, 3.0),
            arm_q2_com_x: rng.uniform(0.1, 1.0),
            arm_q2_inertia_yy: rng.uniform(0.01, 0.2),
            ..double_pendulum::Params::default()
        };
        let q: [f64; 2] = rng.array(-3.0, 3.0);
        let qd: [f64; 2] = rng.array(-2.0, 2.0);
        let (m1, lc1, i1) = (p.arm_q1_mass, p.arm_q1_com_x, p.arm_q1_inertia_yy);
        let (l1, m2, lc2, i2) = (
            p.arm_q2_origin_x,
            p.arm_q2_mass,
            p.arm_q2_com_x,
            p.arm_q2_inertia_yy,
        );
        let g = p.gravity_z;
        let (c2, s2) = (q[1].cos(), q[1].sin());
        let h11 = i1 + i2 + m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2);
        let h12 = i2 + m2 * (lc2 * lc2 + l1 * lc2 * c2);
        let h22 = i2 + m2 * lc2 * lc2;
        let k = m2 * l1 * lc2 * s2;
        let c_want = [
            -k * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]),
            k * qd[0] * qd[0],
        ];
        let g_want = [
            g * ((m1 * lc1 + m2 * l1) * q[0].cos() + m2 * lc2 * (q[0] + q[1]).cos()),
            g * m2 * lc2 * (q[0] + q[1]).cos(),
        ];
        let mut h = [[0.0; 2]; 2];
        double_pendulum::mass_matrix(&p, &q, &mut h);
        close(h.as_flattened(), &[h11, h12, h12, h22], "H");
        let mut c = [0.0; 2];
        double_pendulum::velocity_terms(&p, &q, &qd, &[], &mut c);
        close(&c, &c_want, "C");
        let mut gt = [0.0; 2];
        double_pendulum::gravity_terms(&p, &q, &[], &mut gt);
        close(&gt, &g_want, "G");
    }
}

/// The cart-pole: cart of mass M on x, pole of mass m with its CM at l along the pole, upright
/// at θ = 0, turning about y.
#[test]
fn cart_pole_matches_its_closed_form() {
    let mut rng = Rng::new(12);
    for _ in 0..STATES {
        let p = cart_pole::Params {
            cart_x_mass: rng.uniform(1.0, 10.0),
            cart_theta_mass: rng.uniform(0.1, 2.0),
            cart_theta_com_z: rng.uniform(0.2, 1.5),
            cart_theta_inertia_yy: rng.uniform(0.01, 0.1),
            ..cart_pole::Params::default()
        };
        let q: [f64; 2] = rng.array(-3.0, 3.0);
        let qd: [f64; 2] = rng.array(-2.0, 2.0);
        let (big_m, m, l, i) = (
            p.cart_x_mass,
            p.cart_theta_mass,
            p.cart_theta_com_z,
            p.cart_theta_inertia_yy,
        );
        let g = p.gravity_z;
        let (c, s) = (q[1].cos(), q[1].sin());
        let mut h = [[0.0; 2]; 2];
        cart_pole::mass_matrix(&p, &q, &mut h);
        close(
            h.as_flattened(),
            &[big_m + m, m * l * c, m * l * c, m * l * l + i],
            "H",
        );
        let mut cv = [0.0; 2];
        cart_pole::velocity_terms(&p, &q, &qd, &[], &mut cv);
        close(&cv, &[-m * l * s * qd[1] * qd[1], 0.0], "C");
        let mut gt = [0.0; 2];
        cart_pole::gravity_terms(&p, &q, &[], &mut gt);
        close(&gt, &[0.0, m * g * l * s], "G");
    }
}

/// A kinematic tree: a torso lift (prismatic along the platform's z) carrying two planar 2-link
/// arms (`on = { arm = "torso", joint = "lift" }`). In closed form, whatever the platform and
/// the joints do: the two arms never couple (`H[left][right] = 0`, Featherstone's
/// branch-induced sparsity); each arm's own block is the planar 2-link arm's, which depends on
/// its elbow alone; the lift moves the whole mass above it along its axis `a = R e_z`, so
/// `H[lift][lift] = m`, `H[lift][x, y, z] = m a` and `G[lift] = -m g · a` (the springs act on the
/// platform only).
#[test]
fn a_torso_carrying_two_arms_matches_its_closed_form() {
    use torso_tree::{DOF, Params};
    let mut rng = Rng::new(22);
    for _ in 0..STATES {
        let p = Params {
            torso_lift_mass: rng.uniform(5.0, 20.0),
            left_shoulder_mass: rng.uniform(0.5, 3.0),
            left_shoulder_com_x: rng.uniform(0.05, 0.3),
            left_shoulder_inertia_zz: rng.uniform(0.005, 0.05),
            left_elbow_origin_x: rng.uniform(0.2, 0.4),
            left_elbow_mass: rng.uniform(0.5, 3.0),
            left_elbow_com_x: rng.uniform(0.05, 0.3),
            left_elbow_inertia_zz: rng.uniform(0.005, 0.05),
            right_elbow_mass: rng.uniform(0.5, 3.0),
            ..Params::default()
        };
        let q: [f64; DOF] = rng.array(-1.2, 1.2);
        let mut h = [[0.0; DOF]; DOF];
        torso_tree::mass_matrix(&p, &q, &mut h);
        // Coordinates: platform 0..6, lift 6, left 7..9, right 9..11.
        for (i, row) in h.iter().enumerate().take(9).skip(7) {
            for (j, &entry) in row.iter().enumerate().take(11).skip(9) {
                assert_eq!(entry, 0.0, "H[{i}][{j}] couples the two arms");
                assert_eq!(h[j][i], 0.0, "H[{j}][{i}] couples the two arms");
            }
        }
        let (m1, c1, i1) = (
            p.left_shoulder_mass,
            p.left_shoulder_com_x,
            p.left_shoulder_inertia_zz,
        );
        let (l, m2, c2, i2) = (
            p.left_elbow_origin_x,
            p.left_elbow_mass,
            p.left_elbow_com_x,
            p.left_elbow_inertia_zz,
        );
        let elbow = q[8].cos();
        let arm = [
            i1 + m1 * c1 * c1 + i2 + m2 * (l * l + c2 * c2 + 2.0 * l * c2 * elbow),
            i2 + m2 * (c2 * c2 + l * c2 * elbow),
            i2 + m2 * c2 * c2,
        ];
        close(
            &[h[7][7], h[7][8], h[8][8]],
            &arm,
            "the left arm's block of H",
        );
        let above = p.torso_lift_mass
            + p.left_shoulder_mass
            + p.left_elbow_mass
            + p.right_shoulder_mass
            + p.right_elbow_mass;
        let axis = platform_z_axis(q[3], q[4], q[5]);
        close(&[h[6][6]], &[above], "H[lift][lift]");
        close(&h[6][..3], &axis.map(|a| above * a), "H[lift][x, y, z]");
        let mut g = [0.0; DOF];
        torso_tree::gravity_terms(&p, &q, &[0.0; 4], &mut g);
        close(&[g[6]], &[-above * p.gravity_z * axis[2]], "G[lift]");
    }
}

/// The platform's z axis in the inertial frame for the model's Euler order zxy:
/// `Rz(yaw) Rx(roll) Ry(pitch) e_z`.
fn platform_z_axis(yaw: f64, roll: f64, pitch: f64) -> [f64; 3] {
    let (sy, cy) = yaw.sin_cos();
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    // Ry(pitch) e_z = (sp, 0, cp); then Rx(roll): (sp, -sr cp, cr cp); then Rz(yaw).
    let v = [sp, -sr * cp, cr * cp];
    [cy * v[0] - sy * v[1], sy * v[0] + cy * v[1], v[2]]
}
