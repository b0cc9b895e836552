//! The velocity terms by the recursive Newton–Euler equations, in each frame's own axes.
//!
//! Lagrange's `C_i = d/dt ∂T/∂qd_i - ∂T/∂q_i` (with `qdd = 0`) is, for a tree of one-degree-of-
//! freedom joints, the force each joint transmits when every acceleration is zero and gravity is
//! off: accelerations outwards from the root, the bodies' inertial forces, then forces inwards,
//! each joint taking its axis' component. The recursion keeps every intermediate shared, which
//! the differentiated Lagrangian does not: measured on two_puma, C costs a fraction of the
//! operations. The two derivations are checked against each other and against Pinocchio.

use crate::expr::{Arena, Id, Symbol};
use crate::kinematics::{Kinematics, TreeFrame, TreeJoint};
use crate::vector::{self, Vector};

/// `C(q, qd)` without the dampers: the joint forces of the motion with `qdd = 0` and no gravity.
pub fn velocity_terms(arena: &mut Arena, kin: &Kinematics, dof: usize) -> Vec<Id> {
    joint_forces(arena, kin, dof, Load::VelocityOnly, &|arena, b, w, a, l| {
        inertial_wrench(arena, &kin.bodies[b], w, a, l)
    })
}

/// The rigid-body inverse dynamics `H qdd + C + G` without springs and dampers, in the
/// acceleration symbols `qdd`, with gravity.
pub fn inverse_dynamics(arena: &mut Arena, kin: &Kinematics, dof: usize) -> Vec<Id> {
    joint_forces(arena, kin, dof, Load::Full, &|arena, b, w, a, l| {
        inertial_wrench(arena, &kin.bodies[b], w, a, l)
    })
}

/// The standard inertial parameters of a body: mass `m`, first moment `h = m c` and inertia
/// `J` about the body frame's origin (`xx, xy, xz, yy, yz, zz`), in the body frame.
pub type StandardInertia = [Id; 10];

/// [`inverse_dynamics`] with each body's inertia given by its standard parameters
/// `standard[b]`, in which the inverse dynamics is linear: the regressor's source.
pub fn inverse_dynamics_standard(
    arena: &mut Arena,
    kin: &Kinematics,
    dof: usize,
    standard: &[StandardInertia],
) -> Vec<Id> {
    joint_forces(arena, kin, dof, Load::Full, &|arena, b, w, a, l| {
        standard_wrench(arena, &standard[b], w, a, l)
    })
}

/// A body's inertial force and its moment about the frame origin from `(m, h, J)`:
/// `f = m a + α × h + ω × (ω × h)`, `n = J α + ω × J ω + h × a`.
fn standard_wrench(
    arena: &mut Arena,
    s: &StandardInertia,
    omega: &Vector,
    alpha: &Vector,
    accel: &Vector,
) -> (Vector, Vector) {
    let m = s[0];
    let h = [s[1], s[2], s[3]];
    let j = [[s[4], s[5], s[6]], [s[5], s[7], s[8]], [s[6], s[8], s[9]]];
    let linear = vector::scale(arena, m, accel);
    let turn = vector::cross(arena, alpha, &h);
    let inner = vector::cross(arena, omega, &h);
    let whirl = vector::cross(arena, omega, &inner);
    let mut force = vector::add(arena, &linear, &turn);
    force = vector::add(arena, &force, &whirl);
    let j_alpha = vector::mul_vector(arena, &j, alpha);
    let j_omega = vector::mul_vector(arena, &j, omega);
    let gyro = vector::cross(arena, omega, &j_omega);
    let lever = vector::cross(arena, &h, accel);
    let mut moment = vector::add(arena, &j_alpha, &gyro);
    moment = vector::add(arena, &moment, &lever);
    (force, moment)
}

/// The inertial force and moment of body `b` given its frame's `ω`, `α` and acceleration.
type Wrench<'a> = dyn Fn(&mut Arena, usize, &Vector, &Vector, &Vector) -> (Vector, Vector) + 'a;

/// What the recursion includes besides the velocities.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Load {
    /// `qdd = 0`, no gravity: the velocity terms.
    VelocityOnly,
    /// The accelerations `qdd` as symbols and gravity (as an upward acceleration of the root).
    Full,
}

fn joint_forces(
    arena: &mut Arena,
    kin: &Kinematics,
    dof: usize,
    load: Load,
    wrench: &Wrench,
) -> Vec<Id> {
    let tree = &kin.tree;
    let zero = vector::zero_vector(arena);
    // Outwards: angular acceleration and acceleration of each frame's origin, own axes.
    let mut alpha: Vec<Vector> = Vec::with_capacity(tree.len());
    let mut accel: Vec<Vector> = Vec::with_capacity(tree.len());
    for frame in tree {
        let (a, l) = match frame.parent {
            None => (zero, root_acceleration(arena, kin, load)),
            Some(p) => outward(arena, frame, &tree[p], &alpha[p], &accel[p], load),
        };
        alpha.push(a);
        accel.push(l);
    }
    // Inwards: force and moment (about the frame origin) each frame passes to its parent.
    let mut force: Vec<Vector> = vec![zero; tree.len()];
    let mut moment: Vec<Vector> = vec![zero; tree.len()];
    for (i, frame) in tree.iter().enumerate() {
        if let Some(b) = frame.body {
            let (f, n) = wrench(arena, b, &frame.omega, &alpha[i], &accel[i]);
            force[i] = f;
            moment[i] = n;
        }
    }
    let mut tau: Vec<Id> = vec![arena.zero(); dof];
    for i in (0..tree.len()).rev() {
        let frame = &tree[i];
        if let Some(joint) = &frame.joint {
            let own = joint.kind.along(
                arena,
                |arena| vector::dot(arena, &joint.axis, &moment[i]),
                |arena| vector::dot(arena, &joint.axis, &force[i]),
            );
            project(arena, &mut tau, joint, own);
        }
        let Some(p) = frame.parent else { continue };
        let f = vector::mul_vector(arena, &frame.rotation, &force[i]);
        let n = vector::mul_vector(arena, &frame.rotation, &moment[i]);
        let lever = vector::cross(arena, &frame.offset, &f);
        let n = vector::add(arena, &n, &lever);
        force[p] = vector::add(arena, &force[p], &f);
        moment[p] = vector::add(arena, &moment[p], &n);
    }
    // The root of a platform is translated with the CM: its force in inertial axes is the
    // generalized force of x, y and z.
    if kin.floating {
        tau[..3].copy_from_slice(&force[0]);
    }
    tau
}

/// Adds a joint's force to its coordinate's, times its multiplier: `τ = Sᵀ τ_full`. A joint
/// with a coordinate of its own is the only one to write it, so the value is kept as it is.
pub fn project(arena: &mut Arena, tau: &mut [Id], joint: &TreeJoint, own: Id) {
    let scaled = if joint.multiplier == 1.0 {
        own
    } else {
        arena.scale(own, joint.multiplier)
    };
    let c = joint.coordinate;
    tau[c] = if tau[c] == arena.zero() {
        scaled
    } else {
        arena.add(tau[c], scaled)
    };
}

/// The child's angular acceleration and origin acceleration from its parent's, with `qdd = 0`.
/// The root's acceleration: `-g` (gravity as an upward acceleration of everything) plus the
/// platform's translational accelerations, for the full load; zero for the velocity terms.
fn root_acceleration(arena: &mut Arena, kin: &Kinematics, load: Load) -> Vector {
    if load == Load::VelocityOnly {
        return vector::zero_vector(arena);
    }
    let g = kin.tree[0].gravity;
    [0, 1, 2].map(|i| {
        let up = arena.neg(g[i]);
        if kin.floating {
            let qdd = arena.symbol(Symbol::Acceleration(i));
            arena.add(up, qdd)
        } else {
            up
        }
    })
}

fn outward(
    arena: &mut Arena,
    frame: &TreeFrame,
    parent: &TreeFrame,
    alpha_p: &Vector,
    accel_p: &Vector,
    load: Load,
) -> (Vector, Vector) {
    let r = &frame.rotation;
    let swept = vector::cross(arena, alpha_p, &frame.offset);
    let whirl_inner = vector::cross(arena, &parent.omega, &frame.offset);
    let whirl = vector::cross(arena, &parent.omega, &whirl_inner);
    let mut linear = vector::add(arena, accel_p, &swept);
    linear = vector::add(arena, &linear, &whirl);
    let mut angular = vector::transpose_mul_vector(arena, r, alpha_p);
    if let Some(joint) = &frame.joint {
        if joint.kind.turns() {
            // d/dt of (Rᵀ ω_p + qd k) in the turning frame: (Rᵀ ω_p) × qd k.
            let rate = joint.rate;
            let carried = vector::transpose_mul_vector(arena, r, &parent.omega);
            let spin = vector::scale(arena, rate, &joint.axis);
            let gyro = vector::cross(arena, &carried, &spin);
            angular = vector::add(arena, &angular, &gyro);
        }
        if joint.kind.slide().is_some() {
            // A sliding joint adds the Coriolis acceleration 2 ω_p × (qd · slide).
            let rate = joint.rate;
            let slide = vector::scale(arena, rate, &joint.slide);
            let coriolis = vector::cross(arena, &parent.omega, &slide);
            let twice = coriolis.map(|c| arena.scale(c, 2.0));
            linear = vector::add(arena, &linear, &twice);
        }
    }
    let mut linear = vector::transpose_mul_vector(arena, r, &linear);
    if let (Load::Full, Some(joint)) = (load, &frame.joint) {
        let qdd = arena.symbol(Symbol::Acceleration(joint.coordinate));
        let qdd = if joint.multiplier == 1.0 {
            qdd
        } else {
            arena.scale(qdd, joint.multiplier)
        };
        let driven = vector::scale(arena, qdd, &joint.axis);
        if joint.kind.turns() {
            angular = vector::add(arena, &angular, &driven);
        }
        if joint.kind.slide().is_some() {
            let slid = joint.kind.slid(arena, driven);
            linear = vector::add(arena, &linear, &slid);
        }
    }
    (angular, linear)
}

/// The body's inertial force `m a_c` and its moment about the frame origin,
/// `I α + ω × I ω + c × m a_c`, in the body frame.
fn inertial_wrench(
    arena: &mut Arena,
    body: &crate::kinematics::Body,
    omega: &Vector,
    alpha: &Vector,
    accel: &Vector,
) -> (Vector, Vector) {
    let c = &body.com;
    let tangential = vector::cross(arena, alpha, c);
    let inner = vector::cross(arena, omega, c);
    let centripetal = vector::cross(arena, omega, &inner);
    let mut a_com = vector::add(arena, accel, &tangential);
    a_com = vector::add(arena, &a_com, &centripetal);
    let force = vector::scale(arena, body.mass, &a_com);
    let i_alpha = vector::mul_vector(arena, &body.inertia, alpha);
    let i_omega = vector::mul_vector(arena, &body.inertia, omega);
    let gyro = vector::cross(arena, omega, &i_omega);
    let lever = vector::cross(arena, c, &force);
    let mut moment = vector::add(arena, &i_alpha, &gyro);
    moment = vector::add(arena, &moment, &lever);
    (force, moment)
}
