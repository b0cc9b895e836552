//! The mass matrix from composite rigid bodies, in each frame's own axes.
//!
//! `H_ij = ∂²T/∂qd_i∂qd_j` (paper eq. 34) is, for a tree of one-degree-of-freedom joints, the
//! component along joint `j`'s axis of the momentum that a unit rate of joint `i` gives the
//! composite body of everything outboard of `i`. Each frame's composite (mass, first moment,
//! rotational inertia about its origin) is accumulated once from the leaves inwards; each joint's
//! momentum is then carried towards the root, and every joint it passes reads its entry. This
//! shares what the differentiated kinetic energy computes once per column, and is checked
//! against it and against Pinocchio.

use crate::expr::{Arena, Id};
use crate::kinematics::{Kinematics, TreeJoint};
use crate::model::JointKind;
use crate::vector::{self, Matrix, Vector};

/// Mass, first moment `m c` and rotational inertia about the frame origin, in the frame's axes.
#[derive(Clone, Copy)]
pub(crate) struct Composite {
    pub(crate) mass: Id,
    pub(crate) moment: Vector,
    pub(crate) inertia: Matrix,
}

/// The composite of every frame's subtree, from the leaves inwards.
pub(crate) fn composites(arena: &mut Arena, kin: &Kinematics) -> Vec<Composite> {
    let tree = &kin.tree;
    let zero = arena.zero();
    let empty = Composite {
        mass: zero,
        moment: [zero; 3],
        inertia: [[zero; 3]; 3],
    };
    let mut composite: Vec<Composite> = tree
        .iter()
        .map(|f| f.body.map_or(empty, |b| body(arena, &kin.bodies[b])))
        .collect();
    for i in (1..tree.len()).rev() {
        let Some(p) = tree[i].parent else { continue };
        let moved = carry(arena, &composite[i], &tree[i].rotation, &tree[i].offset);
        composite[p] = add(arena, &composite[p], &moved);
    }
    composite
}

/// The gravity part of `G` (paper eq. 38) from composite masses and first moments: a revolute
/// joint feels `-k · (h × g)`, a prismatic one `-m k · g`, the platform's translations `-M g`,
/// with `g` in the joint frame's axes.
pub fn gravity_terms(arena: &mut Arena, kin: &Kinematics, dof: usize) -> Vec<Id> {
    let composite = composites(arena, kin);
    let mut g = vec![arena.zero(); dof];
    for (i, frame) in kin.tree.iter().enumerate() {
        let Some(joint) = &frame.joint else { continue };
        let c = &composite[i];
        let term = joint.kind.along(
            arena,
            |arena| {
                let torque = vector::cross(arena, &c.moment, &frame.gravity);
                vector::dot(arena, &joint.axis, &torque)
            },
            |arena| {
                let along = vector::dot(arena, &joint.axis, &frame.gravity);
                arena.mul(c.mass, along)
            },
        );
        let own = arena.neg(term);
        crate::newton_euler::project(arena, &mut g, joint, own);
    }
    if kin.floating {
        for (a, &component) in kin.tree[0].gravity.iter().enumerate() {
            let weight = arena.mul(composite[0].mass, component);
            g[a] = arena.neg(weight);
        }
    }
    g
}

/// `H(q)`, N x N, symmetric (`[i][j]` and `[j][i]` the same node).
pub fn mass_matrix(arena: &mut Arena, kin: &Kinematics, dof: usize) -> Vec<Vec<Id>> {
    let tree = &kin.tree;
    let zero = arena.zero();
    let composite = composites(arena, kin);
    let mut h = vec![vec![zero; dof]; dof];
    for (i, frame) in tree.iter().enumerate() {
        let Some(joint) = &frame.joint else { continue };
        let c = &composite[i];
        // The momentum (force f, moment n about the origin) of the composite moving with a unit
        // rate of this joint.
        let (mut f, mut n) = joint.kind.along(
            arena,
            |arena| {
                (
                    vector::cross(arena, &joint.axis, &c.moment),
                    vector::mul_vector(arena, &c.inertia, &joint.axis),
                )
            },
            |arena| {
                (
                    vector::scale(arena, c.mass, &joint.axis),
                    vector::cross(arena, &c.moment, &joint.axis),
                )
            },
        );
        // What a joint feels of the momentum: its motion subspace applied to (f, n).
        let along = |arena: &mut Arena, kind: JointKind, axis: &Vector, f: &Vector, n: &Vector| {
            kind.along(
                arena,
                |arena| vector::dot(arena, axis, n),
                |arena| vector::dot(arena, axis, f),
            )
        };
        let own = along(arena, joint.kind, &joint.axis, &f, &n);
        accumulate(arena, &mut h, driver(joint), driver(joint), true, own);
        let mut k = i;
        while let Some(p) = tree[k].parent {
            f = vector::mul_vector(arena, &tree[k].rotation, &f);
            n = vector::mul_vector(arena, &tree[k].rotation, &n);
            let lever = vector::cross(arena, &tree[k].offset, &f);
            n = vector::add(arena, &n, &lever);
            if let Some(ancestor) = &tree[p].joint {
                let entry = along(arena, ancestor.kind, &ancestor.axis, &f, &n);
                accumulate(arena, &mut h, driver(ancestor), driver(joint), false, entry);
            }
            k = p;
        }
        if kin.floating {
            // The platform's translations move the root along the inertial axes.
            for (a, &component) in f.iter().enumerate() {
                accumulate(arena, &mut h, (a, 1.0), driver(joint), false, component);
            }
        }
    }
    if kin.floating {
        for a in 0..3 {
            accumulate(arena, &mut h, (a, 1.0), (a, 1.0), true, composite[0].mass);
        }
    }
    h
}

/// The coordinate that drives a joint and the joint's rate per unit rate of it.
fn driver(joint: &TreeJoint) -> (usize, f64) {
    (joint.coordinate, joint.multiplier)
}

/// Adds the entry `value` of the full tree's mass matrix between two joints (driven by
/// `(coordinate, multiplier)`; `same` when they are one joint) to the reduced matrix:
/// `H = Sᵀ H_full S`. The full entry `(a, b)` stands for `(b, a)` too, so two joints driven by
/// one coordinate add it twice. Without mimic joints every entry is written once, as it is.
fn accumulate(
    arena: &mut Arena,
    h: &mut [Vec<Id>],
    (i, mi): (usize, f64),
    (j, mj): (usize, f64),
    same: bool,
    value: Id,
) {
    let mut factor = mi * mj;
    if i == j && !same {
        factor *= 2.0;
    }
    let scaled = if factor == 1.0 {
        value
    } else {
        arena.scale(value, factor)
    };
    let zero = arena.zero();
    let sum = if h[i][j] == zero {
        scaled
    } else {
        arena.add(h[i][j], scaled)
    };
    h[i][j] = sum;
    h[j][i] = sum;
}

/// A body's composite about its frame origin: `J = I_c + m (|c|² E - c cᵀ)`.
fn body(arena: &mut Arena, b: &crate::kinematics::Body) -> Composite {
    let moment = vector::scale(arena, b.mass, &b.com);
    let zero = arena.zero();
    let inertia = shift(arena, &b.inertia, b.mass, &b.com, &[zero; 3]);
    Composite {
        mass: b.mass,
        moment,
        inertia,
    }
}

/// A child's composite in its parent's axes, about the parent's origin.
fn carry(arena: &mut Arena, c: &Composite, rotation: &Matrix, offset: &Vector) -> Composite {
    let moment_rotated = vector::mul_vector(arena, rotation, &c.moment);
    let rotated = rotate(arena, rotation, &c.inertia);
    let inertia = shift(arena, &rotated, c.mass, offset, &moment_rotated);
    let carried = vector::scale(arena, c.mass, offset);
    Composite {
        mass: c.mass,
        moment: vector::add(arena, &moment_rotated, &carried),
        inertia,
    }
}

/// The parallel-axis theorem for a composite of mass `m` whose first moment about its own
/// origin is `h`, moved by `r`: `J + m (|r|² E - r rᵀ) + 2 (r·h) E - r hᵀ - h rᵀ`.
fn shift(arena: &mut Arena, j: &Matrix, m: Id, r: &Vector, h: &Vector) -> Matrix {
    let r2 = vector::dot(arena, r, r);
    let rh = vector::dot(arena, r, h);
    let mut out = *j;
    for a in 0..3 {
        for b in a..3 {
            let mut terms = vec![(j[a][b], 1.0)];
            let rr = arena.mul(r[a], r[b]);
            let m_rr = arena.mul(m, rr);
            terms.push((m_rr, -1.0));
            let cross_ab = arena.mul(r[a], h[b]);
            let cross_ba = arena.mul(h[a], r[b]);
            terms.push((cross_ab, -1.0));
            terms.push((cross_ba, -1.0));
            if a == b {
                let m_r2 = arena.mul(m, r2);
                terms.push((m_r2, 1.0));
                terms.push((rh, 2.0));
            }
            let entry = arena.linear_combination(&terms);
            out[a][b] = entry;
            out[b][a] = entry;
        }
    }
    out
}

/// `R J Rᵀ`.
fn rotate(arena: &mut Arena, r: &Matrix, j: &Matrix) -> Matrix {
    let rj = vector::mul_matrix(arena, r, j);
    let mut out = *j;
    for a in 0..3 {
        for b in a..3 {
            let entry = vector::dot(arena, &rj[a], &r[b]);
            out[a][b] = entry;
            out[b][a] = entry;
        }
    }
    out
}

fn add(arena: &mut Arena, a: &Composite, b: &Composite) -> Composite {
    let inertia = [0, 1, 2].map(|i| vector::add(arena, &a.inertia[i], &b.inertia[i]));
    Composite {
        mass: arena.add(a.mass, b.mass),
        moment: vector::add(arena, &a.moment, &b.moment),
        inertia,
    }
}
