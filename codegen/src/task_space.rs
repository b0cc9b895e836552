//! Task space: the poses, Jacobians and bias accelerations of named frames, the system's centre
//! of mass, and the wheel loads, as expressions in `q` and `qd`.
//!
//! Poses are built down the kinematic tree in inertial axes (`R = R_parent R_joint`,
//! `p = p_parent + R_parent offset`), sharing the joint rotations the dynamics already built.
//! Velocities are the time derivative of the position along the motion (`q̇ = qd`) and the
//! angular velocity of the tree (each frame's, rotated into inertial axes); the Jacobian's
//! column `j` is their coefficient of `qd_j`, and the bias acceleration `J̇ qd` their time
//! derivative along the motion with `qdd = 0` (the classical acceleration of the origin).
//! Everything is in inertial axes, as Pinocchio's LOCAL_WORLD_ALIGNED: `[v; ω] = J qd`.

use crate::diff::Tangent;
use crate::expr::{Arena, Id, Symbol};
use crate::kinematics::Kinematics;
use crate::model::{FrameBody, Model};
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
    let mut along_motion = motion(arena, n);
    let mut per_speed: Vec<Tangent> = (0..n)
        .map(|j| Tangent::partial(arena, Symbol::Speed(j)))
        .collect();
    let mut frames = Vec::with_capacity(model.frames.len());
    for spec in &model.frames {
        let k = tree_index(kin, spec.body);
        let (body_rotation, body_position) = &poses[k];
        let doc = format!("origin of frame `{}` in its body's frame, m", spec.name);
        let offset = params.vector(
            arena,
            &format!("{}_position", spec.name),
            spec.position,
            &doc,
        );
        let fixed = vector::constant_matrix(arena, spec.rotation);
        let rotation = vector::mul_matrix(arena, body_rotation, &fixed);
        let moved = vector::mul_vector(arena, body_rotation, &offset);
        let position = vector::add(arena, body_position, &moved);
        let linear = position.map(|x| along_motion.apply(arena, x));
        let angular = vector::mul_vector(arena, body_rotation, &kin.tree[k].omega);
        let velocity = [
            linear[0], linear[1], linear[2], angular[0], angular[1], angular[2],
        ];
        let jacobian = (0..6)
            .map(|row| {
                (0..n)
                    .map(|j| per_speed[j].apply(arena, velocity[row]))
                    .collect()
            })
            .collect();
        let bias = velocity.map(|v| along_motion.apply(arena, v));
        frames.push(FrameTerms {
            position,
            rotation,
            jacobian,
            velocity,
            bias,
        });
    }
    let (total_mass, com) = centre_of_mass(arena, kin, &poses);
    let com_velocity = com.map(|x| along_motion.apply(arena, x));
    let com_jacobian = (0..3)
        .map(|row| {
            (0..n)
                .map(|j| per_speed[j].apply(arena, com_velocity[row]))
                .collect()
        })
        .collect();
    let com_bias = com_velocity.map(|v| along_motion.apply(arena, v));
    TaskSpace {
        frames,
        total_mass,
        com,
        com_jacobian,
        com_bias,
    }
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
        FrameBody::Link(coordinate) => kin.tree.iter().position(|f| {
            f.joint.as_ref().is_some_and(|j| j.coordinate == coordinate)
                && f.body.is_some_and(|b| kin.bodies[b].name != "platform")
        }),
    }
    // Validation only lets through frames on bodies the model has.
    .unwrap_or(0)
}

/// Total mass and centre of mass `Σ m_b (p_b + R_b c_b) / Σ m_b` of every body.
fn centre_of_mass(arena: &mut Arena, kin: &Kinematics, poses: &[(Matrix, Vector)]) -> (Id, Vector) {
    let mut masses = Vec::new();
    let mut moments: [Vec<Id>; 3] = Default::default();
    for (k, frame) in kin.tree.iter().enumerate() {
        let Some(b) = frame.body else { continue };
        let body = &kin.bodies[b];
        let (r, p) = &poses[k];
        let moved = vector::mul_vector(arena, r, &body.com);
        let com = vector::add(arena, p, &moved);
        masses.push(body.mass);
        for (axis, moment) in moments.iter_mut().enumerate() {
            moment.push(arena.mul(body.mass, com[axis]));
        }
    }
    let total = arena.sum(&masses);
    let inverse = arena.pow(total, -1);
    let com = [0, 1, 2].map(|axis| {
        let moment = arena.sum(&moments[axis]);
        arena.mul(moment, inverse)
    });
    (total, com)
}

/// The time derivative along the motion with `qdd = 0`: `q_i → qd_i`.
fn motion(arena: &mut Arena, n: usize) -> Tangent {
    let seeds: Vec<(Symbol, Id)> = (0..n)
        .map(|i| (Symbol::Coordinate(i), arena.symbol(Symbol::Speed(i))))
        .collect();
    Tangent::new(seeds)
}
