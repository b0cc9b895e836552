//! The rigid bodies a model is made of, in numbers: vectors and matrices, links and their
//! inertias, joints and how they are driven, and the checks an inertia must pass. Shared by the
//! model file's validation (`crate::model`) and the URDF import (`crate::urdf`), which both build
//! them; it depends on neither.

/// A 3-vector of numbers from the model file.
pub type Vec3 = [f64; 3];

/// A 3x3 matrix of numbers from the model file, row-major.
pub type Mat3 = [[f64; 3]; 3];

/// Where a URDF link sits once the chain is reduced to moving joints.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkPlacement {
    /// The URDF link's name.
    pub name: String,
    /// The joint (index in the arm) whose link it is part of; `None`: the mount frame.
    pub joint: Option<usize>,
    /// Its origin in that frame, m.
    pub position: Vec3,
    /// Its axes in that frame.
    pub rotation: Mat3,
}

pub use crate::joint::JointKind;

/// A joint and the link it moves.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// Name of the joint, unique in its arm.
    pub name: String,
    /// How it moves its link: revolute, prismatic or helical.
    pub kind: JointKind,
    /// Unit axis in the joint frame.
    pub axis: Vec3,
    /// Origin of the joint frame in the parent link's frame, m.
    pub origin: Vec3,
    /// Orientation of the joint frame (at zero coordinate) in the parent link's frame.
    pub origin_rotation: Mat3,
    /// The link the joint moves; its frame is the joint frame.
    pub link: Link,
    /// The joint whose link this one hangs from (its index in the arm, always before this
    /// one); `None`: the arm's mount. An arm of `[[arm.joint]]` tables is a chain (each joint
    /// hangs from the one before); a URDF arm can branch where a mimic joint sits beside the
    /// chain (a gripper's second finger).
    pub parent: Option<usize>,
    /// Whether the joint has a coordinate of its own or follows another (a URDF `<mimic>`).
    pub drive: Drive,
    /// The joint's name in the URDF file it came from, when it came from one: the name the
    /// generated documentation quotes beside the coordinate's.
    pub urdf_name: Option<String>,
    /// What the joint's drive adds: rotor inertia, viscous damping, Coulomb friction.
    pub drive_train: DriveTrain,
}

/// A joint's actuator and transmission: `τ_joint = a qdd + d qd + f tanh(qd / v_s)` on top of
/// the rigid bodies' (`v_s` the model's `friction_smoothing`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DriveTrain {
    /// Armature: the rotor's inertia reflected through the gear (`J_m G²`), kg m² or kg, added
    /// to H's diagonal.
    pub armature: f64,
    /// Viscous damping, N m s/rad or N s/m.
    pub damping: f64,
    /// Coulomb friction, N m or N.
    pub friction: f64,
}

/// What sets a joint's angle (or slide).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Drive {
    /// Its own generalized coordinate.
    Coordinate,
    /// `multiplier * q + offset` of the coordinate of another joint of the same arm (URDF
    /// `<mimic>`): the joint adds no coordinate, and the equations of motion are those of the
    /// system reduced by `q_full = S q + offset` (`H = Sᵀ H_full S`).
    Mimic {
        /// Index in the arm of the joint it follows, whose drive is [`Drive::Coordinate`].
        leader: usize,
        /// Factor on the leader's coordinate.
        multiplier: f64,
        /// Added to the product, rad or m.
        offset: f64,
    },
}

/// The inertial properties of a link, in its own frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Link {
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass in the link frame, m.
    pub com: Vec3,
    /// Inertia about the CM in the link frame, kg m^2, symmetric.
    pub inertia: Mat3,
}

/// `v / |v|` and `|v|`, `None` for a vector too short to give a direction. The length is taken
/// of `v` scaled by its largest component, so that neither huge components (whose squares
/// overflow) nor tiny ones (whose squares underflow) lose the direction.
pub fn unit_vector(v: Vec3) -> Option<(Vec3, f64)> {
    let largest = v.iter().fold(0.0_f64, |m, c| m.max(c.abs()));
    if largest == 0.0 || !largest.is_finite() {
        return None;
    }
    let scaled = v.map(|c| c / largest);
    let norm = scaled.iter().map(|c| c * c).sum::<f64>().sqrt();
    let length = largest * norm;
    if length < 1e-9 {
        return None;
    }
    Some((scaled.map(|c| c / norm), length))
}

/// What makes a matrix not the inertia of a rigid body.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum InertiaProblem {
    /// A component is NaN or infinite.
    #[error("every inertia component must be a finite number")]
    NotFinite,
    /// `[i][j]` differs from `[j][i]`.
    #[error("the inertia matrix must be symmetric: entry [{i}][{j}] is {a} but [{j}][{i}] is {b}")]
    Asymmetric {
        /// Row of the upper entry.
        i: usize,
        /// Column of the upper entry.
        j: usize,
        /// The upper entry.
        a: f64,
        /// The lower entry.
        b: f64,
    },
    /// A principal moment is negative.
    #[error("the inertia matrix is not positive semi-definite: its principal moments are {0:?}")]
    NotPositive(Vec<f64>),
    /// The largest principal moment exceeds the sum of the other two.
    #[error("the principal moments {all:?} break the triangle inequality ({a} + {b} < {c}): no rigid body has this inertia", all = .0, a = .0[0], b = .0[1], c = .0[2])]
    Triangle(Vec<f64>),
}

/// Why `m` is not the inertia of a rigid body, if it is not: principal moments not negative,
/// and each at most the sum of the other two (a rigid body's mass sits at distances that make
/// `I_a + I_b >= I_c`).
pub fn inertia_problem(m: &Mat3) -> Option<InertiaProblem> {
    let m = *m;
    if m.iter().flatten().any(|v| !v.is_finite()) {
        return Some(InertiaProblem::NotFinite);
    }
    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
        if m[i][j] != m[j][i] {
            return Some(InertiaProblem::Asymmetric {
                i,
                j,
                a: m[i][j],
                b: m[j][i],
            });
        }
    }
    let matrix = nalgebra::Matrix3::from_fn(|i, j| m[i][j]);
    let mut moments: Vec<f64> = matrix.symmetric_eigenvalues().iter().copied().collect();
    moments.sort_by(f64::total_cmp);
    let tolerance = 1e-9 * moments.iter().map(|x| x.abs()).sum::<f64>();
    if moments[0] < -tolerance {
        return Some(InertiaProblem::NotPositive(moments));
    }
    if moments[0] + moments[1] < moments[2] - tolerance {
        return Some(InertiaProblem::Triangle(moments));
    }
    None
}

/// The largest magnitude of an orientation angle (roll, pitch, yaw), rad: any orientation is
/// reached within ±π, and vendors' files write up to 2π; beyond a few turns a number is a
/// mistake (a value in degrees, a pasted length).
pub const MAX_ANGLE: f64 = 4.0 * std::f64::consts::PI;

/// The 3x3 identity.
pub const IDENTITY: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// The sine and cosine of `angle`, exact (0 and ±1) at the multiples of π/2 as a file writes
/// them (within a few units in the last place, about 1e-15 rad: `1.5707963267948966` is π/2
/// rounded to f64, whose cosine would be 6.1e-17). A fixed rotation by a quarter turn then stays a signed
/// permutation, and every product with its zeros folds out of the generated code. An angle
/// written to fewer digits (`1.5708`) is not a quarter turn and keeps its value, as Pinocchio
/// reads it.
pub(crate) fn sin_cos(angle: f64) -> (f64, f64) {
    let quarters = (angle / std::f64::consts::FRAC_PI_2).round();
    let off = angle - quarters * std::f64::consts::FRAC_PI_2;
    if off.abs() > 4.0 * f64::EPSILON * angle.abs().max(1.0) {
        return angle.sin_cos();
    }
    match (quarters as i64).rem_euclid(4) {
        0 => (0.0, 1.0),
        1 => (1.0, 0.0),
        2 => (0.0, -1.0),
        _ => (-1.0, 0.0),
    }
}

/// The rotation of URDF's (and the model file's) roll-pitch-yaw, `Rz(yaw) Ry(pitch) Rx(roll)`,
/// with [`sin_cos`]: exactly the identity for zero angles, a signed permutation for quarter
/// turns.
pub(crate) fn rpy(a: &[f64; 3]) -> Mat3 {
    let ((sr, cr), (sp, cp), (sy, cy)) = (sin_cos(a[0]), sin_cos(a[1]), sin_cos(a[2]));
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

/// `m v`.
pub(crate) fn mat_vec(m: &Mat3, v: &Vec3) -> Vec3 {
    std::array::from_fn(|i| (0..3).map(|k| m[i][k] * v[k]).sum())
}

/// `a b`.
pub(crate) fn mat_mul(a: &Mat3, b: &Mat3) -> Mat3 {
    std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    // The literals are the point: angles as files write them.
    #[allow(clippy::approx_constant)]
    #[test]
    fn quarter_turns_have_an_exact_sine_and_cosine() {
        for k in -8i32..=8 {
            let angle = f64::from(k) * FRAC_PI_2;
            let (s, c) = sin_cos(angle);
            let want = [(0.0, 1.0), (1.0, 0.0), (0.0, -1.0), (-1.0, 0.0)][k.rem_euclid(4) as usize];
            assert_eq!((s, c), want, "{k} quarter turns");
            // Never further from the f64 functions than their rounding.
            let (fs, fc) = angle.sin_cos();
            assert!((s - fs).abs() < 1e-14 && (c - fc).abs() < 1e-14, "{k}");
        }
        // As files write them: f64's π/2, π and -π/2.
        assert_eq!(sin_cos(1.5707963267948966), (1.0, 0.0));
        assert_eq!(sin_cos(PI), (0.0, -1.0));
        assert_eq!(sin_cos(-1.5707963267948966), (-1.0, 0.0));
    }

    #[allow(clippy::approx_constant)]
    #[test]
    fn other_angles_keep_their_value() {
        for angle in [1.5708, 1.57079632679, FRAC_PI_2 + 1e-12, 0.3, -2.0, 1e-12] {
            assert_eq!(sin_cos(angle), angle.sin_cos(), "{angle}");
        }
        // Below a few units in the last place of a quarter turn, an angle is none.
        assert_eq!(sin_cos(1e-16), (0.0, 1.0));
    }

    #[test]
    fn a_rotation_by_quarter_turns_is_a_signed_permutation() {
        let r = rpy(&[FRAC_PI_2, -FRAC_PI_2, PI]);
        for row in &r {
            assert!(row.iter().all(|x| [-1.0, 0.0, 1.0].contains(x)), "{r:?}");
            assert_eq!(row.iter().filter(|x| **x != 0.0).count(), 1, "{r:?}");
        }
        // The same rotation as the f64 functions give, to their rounding.
        let (sr, cr, sp, cp, sy, cy) = (
            FRAC_PI_2.sin(),
            FRAC_PI_2.cos(),
            (-FRAC_PI_2).sin(),
            (-FRAC_PI_2).cos(),
            PI.sin(),
            PI.cos(),
        );
        let plain = [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ];
        for i in 0..3 {
            for j in 0..3 {
                assert!((r[i][j] - plain[i][j]).abs() < 1e-15);
            }
        }
        assert_eq!(rpy(&[0.0; 3]), IDENTITY);
    }
}
