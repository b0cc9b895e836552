//! Task space: the poses, Jacobians and bias accelerations of named frames, the system's centre
//! of mass, and the wheel loads, as expressions in `q` and `qd`.
//!
//! Everything is in inertial axes, as Pinocchio's LOCAL_WORLD_ALIGNED: `[v; ω] = J qd`. One
//! pass down the kinematic tree gives, for every frame, its pose (`R = R_parent R_joint`,
//! `p = p_parent + R_parent offset`, sharing the joint rotations the dynamics built), its joint's
//! axis `a` in inertial axes, and its motion with `qdd = 0`:
//! `ω = ω_parent + a qd`, `v = v_parent + ω_parent × r`, `α = α_parent + ω_parent × a qd`,
//! `a_origin = a_parent + α_parent × r + ω_parent × (ω_parent × r)` (`r` from the parent's
//! origin; a prismatic joint adds `a qd` to `v` and `2 ω_parent × a qd` to the acceleration).
//! A frame's Jacobian column of a revolute joint is `[a × (p - p_joint); a]`, of a prismatic
//! one `[a; 0]`; its `J̇ qd` is the classical acceleration of its origin and the angular
//! acceleration from the same pass. The centre of mass's Jacobian column is the joint's, applied
//! to the first moment and mass of the bodies beyond it (composite bodies), and its `J̇ qd` the
//! mass-weighted classical accelerations of the bodies' centres of mass.
//!
//! The centroidal angular momentum `L_G = Σ R I Rᵀ ω + m (c_b - c) × v_b` (about the system's
//! centre of mass `c`) is built from the same pass: its Jacobian `A_G = ∂L_G/∂qd` from the
//! composite bodies, its rate at `qdd = 0` as `Σ R I Rᵀ α + ω × (R I Rᵀ ω) + m (c_b - c) × a_b`
//! (the terms `m (v_b - v_c) × v_b` sum to zero). With the corners' upper points, they are what
//! the stability measures of the runtime need.

use crate::expr::{Arena, Id, Symbol};
use crate::kinematics::Kinematics;
// A joint's column entry goes to its coordinate's, times its multiplier: `J = J_full S`.
use crate::model::{FrameBody, Model};
use crate::newton_euler::project;
use crate::params::Parameters;
use crate::vector::{self, Matrix, Vector};

/// One named frame's terms.
#[derive(Clone, Debug)]
pub struct FrameTerms {
    /// Origin in the inertial frame.
    pub position: Vector,
    /// Axes in inertial coordinates: column `k` is the frame's axis `k`.
    pub rotation: Matrix,
    /// `[v; ω] = J qd`: rows 0-2 the linear velocity of the origin, 3-5 the angular velocity,
    /// both in inertial axes; N columns.
    pub jacobian: Vec<Vec<Id>>,
    /// `J qd`, the same six components.
    pub velocity: [Id; 6],
    /// `J̇ qd`: the classical acceleration of the origin and the angular acceleration at
    /// `qdd = 0`.
    pub bias: [Id; 6],
}

/// The task-space terms of a model.
#[derive(Clone, Debug)]
pub struct TaskSpace {
    /// The named frames, in the model's order.
    pub frames: Vec<FrameTerms>,
    /// The system's total mass.
    pub total_mass: Id,
    /// Centre of mass of the whole system in the inertial frame.
    pub com: Vector,
    /// Its Jacobian, 3 x N: `ċ = J_com qd`.
    pub com_jacobian: Vec<Vec<Id>>,
    /// `J̇_com qd`: the acceleration of the centre of mass at `qdd = 0`.
    pub com_bias: Vector,
    /// `A_G`, 3 x N: the angular momentum about the centre of mass is `A_G qd`.
    pub angular_momentum_jacobian: Vec<Vec<Id>>,
    /// `Ȧ_G qd`: the rate of the angular momentum about the centre of mass at `qdd = 0`.
    pub angular_momentum_bias: Vector,
    /// Each corner's upper point in the inertial frame.
    pub corner_points: Vec<Vector>,
    /// Gravity in the inertial frame.
    pub gravity: Vector,
}

/// Builds the task-space terms; `params` gives the frames' placements as parameters.
pub fn build(
    model: &Model,
    kin: &Kinematics,
    arena: &mut Arena,
    params: &mut Parameters,
) -> TaskSpace {
    let n = model.dof();
    let poses = world_poses(arena, kin);
    let motion = world_motion(arena, kin, &poses);
    let mut frames = Vec::with_capacity(model.frames.len());
    for spec in &model.frames {
        let k = tree_index(kin, spec.body);
        let (body_rotation, body_position) = &poses[k];
        let doc = format!("origin of frame `{}` in its body's frame, m", spec.name);
        let local = params.vector(
            arena,
            &format!("{}_position", spec.name),
            spec.position,
            &doc,
        );
        let fixed = vector::constant_matrix(arena, spec.rotation);
        let rotation = vector::mul_matrix(arena, body_rotation, &fixed);
        let offset = vector::mul_vector(arena, body_rotation, &local);
        let position = vector::add(arena, body_position, &offset);
        let point = motion[k].of_point(arena, &offset);
        let velocity = six(&point.velocity, &motion[k].omega);
        let bias = six(&point.acceleration, &motion[k].alpha);
        let jacobian = point_jacobian(arena, kin, &poses, &motion, k, n, &position, true);
        frames.push(FrameTerms {
            position,
            rotation,
            jacobian,
            velocity,
            bias,
        });
    }
    let com = centre_of_mass(arena, kin, &poses, &motion, n);
    let (angular_momentum_jacobian, angular_momentum_bias) =
        centroidal_angular_momentum(arena, kin, &poses, &motion, &com.position, n);
    let corner_points = corner_points(arena, kin, &poses);
    TaskSpace {
        frames,
        total_mass: com.total_mass,
        com: com.position,
        com_jacobian: com.jacobian,
        com_bias: com.bias,
        angular_momentum_jacobian,
        angular_momentum_bias,
        corner_points,
        gravity: kin.gravity,
    }
}

/// Each corner's upper point in the inertial frame: the platform's position plus its rotation
/// applied to the point.
fn corner_points(arena: &mut Arena, kin: &Kinematics, poses: &[(Matrix, Vector)]) -> Vec<Vector> {
    if kin.corner_points.is_empty() {
        return Vec::new();
    }
    let (rotation, position) = poses[tree_index(kin, FrameBody::Platform)];
    kin.corner_points
        .iter()
        .map(|point| {
            let offset = vector::mul_vector(arena, &rotation, point);
            vector::add(arena, &position, &offset)
        })
        .collect()
}

/// `A_G` (3 x N) and `Ȧ_G qd` of the angular momentum about the centre of mass `com`.
///
/// A joint's column is the angular momentum about `c` of its subtree turning (or sliding) at a
/// unit rate: with the subtree's composite about the joint frame's origin `p` (rotational inertia
/// `J`, first moment `h`, mass `m`, the frame's axes turned by `R`, axis `a`),
/// `R J Rᵀ a + (p - c) × (a × R h)` for a revolute joint and `(R h + m (p - c)) × a` for a
/// prismatic one; the platform's translations move everything alike and give none.
fn centroidal_angular_momentum(
    arena: &mut Arena,
    kin: &Kinematics,
    poses: &[(Matrix, Vector)],
    motion: &[Motion],
    com: &Vector,
    n: usize,
) -> (Vec<Vec<Id>>, Vector) {
    let mut rate: [Vec<Id>; 3] = Default::default();
    for (k, frame) in kin.tree.iter().enumerate() {
        let Some(b) = frame.body else { continue };
        let body = &kin.bodies[b];
        let (r, p) = &poses[k];
        let offset = vector::mul_vector(arena, r, &body.com);
        let centre = vector::add(arena, p, &offset);
        let point = motion[k].of_point(arena, &offset);
        let (omega, alpha) = (motion[k].omega, motion[k].alpha);
        // R I Rᵀ x, without forming the inertia in inertial axes.
        let turned_inertia = |arena: &mut Arena, x: &Vector| {
            let local = vector::transpose_mul_vector(arena, r, x);
            let moment = vector::mul_vector(arena, &body.inertia, &local);
            vector::mul_vector(arena, r, &moment)
        };
        let spin = turned_inertia(arena, &omega);
        let spin_acceleration = turned_inertia(arena, &alpha);
        let gyroscopic = vector::cross(arena, &omega, &spin);
        let lever = sub(arena, &centre, com);
        let orbit_rate = vector::cross(arena, &lever, &point.acceleration);
        for axis in 0..3 {
            let orbital_rate = arena.mul(body.mass, orbit_rate[axis]);
            rate[axis].extend([spin_acceleration[axis], gyroscopic[axis], orbital_rate]);
        }
    }
    let bias = rate.map(|terms| arena.sum(&terms));
    let zero = arena.zero();
    let mut jacobian = vec![vec![zero; n]; 3];
    let composite = crate::composite::composites(arena, kin);
    for (k, frame) in kin.tree.iter().enumerate() {
        let Some(joint) = &frame.joint else { continue };
        let (r, p) = &poses[k];
        let c = &composite[k];
        let axis = motion[k].axis;
        let moment = vector::mul_vector(arena, r, &c.moment);
        let from_centre = sub(arena, p, com);
        let column = joint.kind.along(
            arena,
            |arena| {
                let local = vector::mul_vector(arena, &c.inertia, &joint.axis);
                let spin = vector::mul_vector(arena, r, &local);
                let swept = vector::cross(arena, &axis, &moment);
                let orbit = vector::cross(arena, &from_centre, &swept);
                vector::add(arena, &spin, &orbit)
            },
            |arena| {
                let carried = vector::scale(arena, c.mass, &from_centre);
                let total = vector::add(arena, &moment, &carried);
                vector::cross(arena, &total, &axis)
            },
        );
        for i in 0..3 {
            project(arena, &mut jacobian[i], joint, column[i]);
        }
    }
    (jacobian, bias)
}

fn six(linear: &Vector, angular: &Vector) -> [Id; 6] {
    [
        linear[0], linear[1], linear[2], angular[0], angular[1], angular[2],
    ]
}

/// The motion of a tree frame with `qdd = 0`, inertial axes.
#[derive(Clone, Copy)]
struct Motion {
    /// The joint's axis (zero for a frame without a joint).
    axis: Vector,
    /// Angular velocity.
    omega: Vector,
    /// Velocity of the origin.
    velocity: Vector,
    /// Angular acceleration.
    alpha: Vector,
    /// Classical acceleration of the origin.
    acceleration: Vector,
}

/// The velocity and classical acceleration of a point.
struct PointMotion {
    velocity: Vector,
    acceleration: Vector,
}

impl Motion {
    /// The motion of the point at `offset` (inertial axes) from this frame's origin, fixed to it:
    /// `v + ω × o` and `a + α × o + ω × (ω × o)`.
    fn of_point(&self, arena: &mut Arena, offset: &Vector) -> PointMotion {
        let swept = vector::cross(arena, &self.omega, offset);
        let velocity = vector::add(arena, &self.velocity, &swept);
        let tangential = vector::cross(arena, &self.alpha, offset);
        let centripetal = vector::cross(arena, &self.omega, &swept);
        let turned = vector::add(arena, &tangential, &centripetal);
        let acceleration = vector::add(arena, &self.acceleration, &turned);
        PointMotion {
            velocity,
            acceleration,
        }
    }
}

/// The motion of every tree frame, parents first.
fn world_motion(arena: &mut Arena, kin: &Kinematics, poses: &[(Matrix, Vector)]) -> Vec<Motion> {
    let mut motion: Vec<Motion> = Vec::with_capacity(kin.tree.len());
    let zero = vector::zero_vector(arena);
    for (k, frame) in kin.tree.iter().enumerate() {
        let Some(parent) = frame.parent else {
            let velocity = if kin.floating {
                [0, 1, 2].map(|i| arena.symbol(Symbol::Speed(i)))
            } else {
                zero
            };
            motion.push(Motion {
                axis: zero,
                omega: zero,
                velocity,
                alpha: zero,
                acceleration: zero,
            });
            continue;
        };
        let up = motion[parent];
        let r = vector::mul_vector(arena, &poses[parent].0, &frame.offset);
        let origin = up.of_point(arena, &r);
        let mut next = Motion {
            axis: zero,
            omega: up.omega,
            velocity: origin.velocity,
            alpha: up.alpha,
            acceleration: origin.acceleration,
        };
        if let Some(joint) = &frame.joint {
            let axis = vector::mul_vector(arena, &poses[k].0, &joint.axis);
            let rate = vector::scale(arena, joint.rate, &axis);
            let turning = vector::cross(arena, &up.omega, &rate);
            next.axis = axis;
            if joint.kind.turns() {
                next.omega = vector::add(arena, &up.omega, &rate);
                next.alpha = vector::add(arena, &up.alpha, &turning);
            }
            if joint.kind.slide().is_some() {
                let (rate, turning) = joint.kind.slid(arena, (rate, turning));
                next.velocity = vector::add(arena, &origin.velocity, &rate);
                let coriolis = vector::add(arena, &turning, &turning);
                next.acceleration = vector::add(arena, &origin.acceleration, &coriolis);
            }
        }
        motion.push(next);
    }
    motion
}

/// The 6 x N (or, without `angular`, 3 x N) Jacobian of the point at `point` fixed to tree frame
/// `k`: a column per joint on the path from the root, `[a × (point - p_joint); a]` for a
/// revolute joint, `[a; 0]` for a prismatic one, the identity for the platform's position.
#[allow(clippy::too_many_arguments)]
fn point_jacobian(
    arena: &mut Arena,
    kin: &Kinematics,
    poses: &[(Matrix, Vector)],
    motion: &[Motion],
    k: usize,
    n: usize,
    point: &Vector,
    angular: bool,
) -> Vec<Vec<Id>> {
    let zero = arena.zero();
    let one = arena.one();
    let rows = if angular { 6 } else { 3 };
    let mut jacobian = vec![vec![zero; n]; rows];
    if kin.floating {
        for (i, row) in jacobian.iter_mut().enumerate().take(3) {
            row[i] = one;
        }
    }
    let mut at = Some(k);
    while let Some(frame) = at {
        if let Some(joint) = &kin.tree[frame].joint {
            let axis = motion[frame].axis;
            let linear = joint.kind.along(
                arena,
                |arena| {
                    let lever = sub(arena, point, &poses[frame].1);
                    vector::cross(arena, &axis, &lever)
                },
                |_| axis,
            );
            for i in 0..3 {
                project(arena, &mut jacobian[i], joint, linear[i]);
                if angular && joint.kind.turns() {
                    project(arena, &mut jacobian[3 + i], joint, axis[i]);
                }
            }
        }
        at = kin.tree[frame].parent;
    }
    jacobian
}

fn sub(arena: &mut Arena, a: &Vector, b: &Vector) -> Vector {
    [0, 1, 2].map(|i| arena.sub(a[i], b[i]))
}

/// `(R, p)` of every frame of the tree in the inertial frame, parents first. The root is the
/// inertial frame, or on a floating platform the frame translated to its CM by `(q0, q1, q2)`.
fn world_poses(arena: &mut Arena, kin: &Kinematics) -> Vec<(Matrix, Vector)> {
    let mut poses: Vec<(Matrix, Vector)> = Vec::with_capacity(kin.tree.len());
    for frame in &kin.tree {
        let pose = match frame.parent {
            None => {
                let position = if kin.floating {
                    [0, 1, 2].map(|i| arena.symbol(Symbol::Coordinate(i)))
                } else {
                    vector::zero_vector(arena)
                };
                (
                    vector::constant_matrix(arena, crate::model::IDENTITY),
                    position,
                )
            }
            Some(parent) => {
                let (r, p) = poses[parent];
                let rotation = vector::mul_matrix(arena, &r, &frame.rotation);
                let moved = vector::mul_vector(arena, &r, &frame.offset);
                (rotation, vector::add(arena, &p, &moved))
            }
        };
        poses.push(pose);
    }
    poses
}

/// The tree frame a named frame's body is.
fn tree_index(kin: &Kinematics, body: FrameBody) -> usize {
    match body {
        FrameBody::Platform => kin.tree.iter().position(|f| f.body == Some(0)),
        FrameBody::Mount(arm) => kin.mounts.get(arm).copied(),
        FrameBody::Link { arm, joint } => kin
            .joint_frames
            .get(arm)
            .and_then(|frames| frames.get(joint))
            .copied(),
    }
    // Validation only lets through frames on bodies the model has.
    .unwrap_or(0)
}

/// The centre of mass and what it needs.
struct CentreOfMass {
    total_mass: Id,
    position: Vector,
    jacobian: Vec<Vec<Id>>,
    bias: Vector,
}

/// Total mass `M`, centre of mass `c = Σ m_b c_b / M`, its Jacobian (a joint's column applied
/// to the mass `m_s` and first moment `h_s` of the bodies beyond it: `(a × (h_s - m_s p)) / M`
/// for a revolute joint, `m_s a / M` for a prismatic one) and `J̇ qd = Σ m_b a_b / M` with
/// `a_b` the classical acceleration of body `b`'s centre of mass.
fn centre_of_mass(
    arena: &mut Arena,
    kin: &Kinematics,
    poses: &[(Matrix, Vector)],
    motion: &[Motion],
    n: usize,
) -> CentreOfMass {
    let frames = kin.tree.len();
    let zero = arena.zero();
    // Per tree frame: the mass and first moment of the bodies it and its descendants carry.
    let mut mass = vec![Vec::new(); frames];
    let mut moment: Vec<[Vec<Id>; 3]> = vec![Default::default(); frames];
    let mut accelerations: [Vec<Id>; 3] = Default::default();
    for (k, frame) in kin.tree.iter().enumerate() {
        let Some(b) = frame.body else { continue };
        let body = &kin.bodies[b];
        let (r, p) = &poses[k];
        let offset = vector::mul_vector(arena, r, &body.com);
        let com = vector::add(arena, p, &offset);
        let weighted = vector::scale(arena, body.mass, &com);
        let point = motion[k].of_point(arena, &offset);
        for (sum, &a) in accelerations.iter_mut().zip(&point.acceleration) {
            sum.push(arena.mul(body.mass, a));
        }
        let mut at = Some(k);
        while let Some(f) = at {
            mass[f].push(body.mass);
            for axis in 0..3 {
                moment[f][axis].push(weighted[axis]);
            }
            at = kin.tree[f].parent;
        }
    }
    let total = arena.sum(&mass[0]);
    // A model without any mass has no centre of mass (and its mass matrix is singular, which
    // the generator reports); its position is written as zero rather than 0/0.
    let inverse = if arena.is_zero(total) {
        arena.zero()
    } else {
        arena.pow(total, -1)
    };
    let per_mass = |arena: &mut Arena, x: Id| arena.mul(x, inverse);
    let first_moment: Vec<Vector> = moment
        .iter()
        .map(|m| [0, 1, 2].map(|axis| arena.sum(&m[axis])))
        .collect();
    let position = first_moment[0].map(|x| per_mass(arena, x));
    let bias = [0, 1, 2].map(|axis| {
        let sum = arena.sum(&accelerations[axis]);
        per_mass(arena, sum)
    });
    let one = arena.one();
    let mut jacobian = vec![vec![zero; n]; 3];
    if kin.floating {
        for (i, row) in jacobian.iter_mut().enumerate() {
            row[i] = one;
        }
    }
    for (k, frame) in kin.tree.iter().enumerate() {
        let Some(joint) = &frame.joint else { continue };
        if mass[k].is_empty() {
            continue;
        }
        let subtree_mass = arena.sum(&mass[k]);
        let axis = motion[k].axis;
        let column: Vector = joint.kind.along(
            arena,
            |arena| {
                let at_joint = vector::scale(arena, subtree_mass, &poses[k].1);
                let lever = sub(arena, &first_moment[k], &at_joint);
                vector::cross(arena, &axis, &lever)
            },
            |arena| vector::scale(arena, subtree_mass, &axis),
        );
        for i in 0..3 {
            let entry = per_mass(arena, column[i]);
            project(arena, &mut jacobian[i], joint, entry);
        }
    }
    CentreOfMass {
        total_mass: total,
        position,
        jacobian,
        bias,
    }
}
