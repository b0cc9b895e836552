//! 3-vectors and 3x3 matrices of expressions, and the few operations the kinematics needs.

use crate::expr::{Arena, Id};

/// A 3-vector of expressions.
pub type Vector = [Id; 3];
/// A 3x3 matrix of expressions, row-major.
pub type Matrix = [[Id; 3]; 3];

/// The vector of numeric constants `v`.
pub fn constant_vector(arena: &mut Arena, v: [f64; 3]) -> Vector {
    v.map(|x| arena.constant(x))
}

/// The matrix of numeric constants `m`.
pub fn constant_matrix(arena: &mut Arena, m: [[f64; 3]; 3]) -> Matrix {
    m.map(|row| row.map(|x| arena.constant(x)))
}

/// The zero vector.
pub fn zero_vector(arena: &mut Arena) -> Vector {
    constant_vector(arena, [0.0; 3])
}

/// `a + b`.
pub fn add(arena: &mut Arena, a: &Vector, b: &Vector) -> Vector {
    [0, 1, 2].map(|i| arena.add(a[i], b[i]))
}

/// `s a` for a scalar expression `s`.
pub fn scale(arena: &mut Arena, s: Id, a: &Vector) -> Vector {
    a.map(|x| arena.mul(s, x))
}

/// `a · b`.
pub fn dot(arena: &mut Arena, a: &Vector, b: &Vector) -> Id {
    let terms: Vec<Id> = (0..3).map(|i| arena.mul(a[i], b[i])).collect();
    arena.sum(&terms)
}

/// `a × b`.
pub fn cross(arena: &mut Arena, a: &Vector, b: &Vector) -> Vector {
    let component = |arena: &mut Arena, i: usize, j: usize| {
        let l = arena.mul(a[i], b[j]);
        let r = arena.mul(a[j], b[i]);
        arena.sub(l, r)
    };
    [
        component(arena, 1, 2),
        component(arena, 2, 0),
        component(arena, 0, 1),
    ]
}

/// `m v`.
pub fn mul_vector(arena: &mut Arena, m: &Matrix, v: &Vector) -> Vector {
    [0, 1, 2].map(|i| dot(arena, &m[i], v))
}

/// `mᵀ v`: a vector of the parent frame expressed in the child frame when `m` rotates child to
/// parent.
pub fn transpose_mul_vector(arena: &mut Arena, m: &Matrix, v: &Vector) -> Vector {
    [0, 1, 2].map(|j| {
        let column = [m[0][j], m[1][j], m[2][j]];
        dot(arena, &column, v)
    })
}

/// `a b`.
pub fn mul_matrix(arena: &mut Arena, a: &Matrix, b: &Matrix) -> Matrix {
    [0, 1, 2].map(|i| {
        [0, 1, 2].map(|j| {
            let column = [b[0][j], b[1][j], b[2][j]];
            dot(arena, &a[i], &column)
        })
    })
}

/// `vᵀ I v`, the quadratic form of a symmetric matrix.
pub fn quadratic_form(arena: &mut Arena, m: &Matrix, v: &Vector) -> Id {
    let mut terms = Vec::with_capacity(9);
    for i in 0..3 {
        for j in 0..3 {
            terms.push(arena.product(&[m[i][j], v[i], v[j]]));
        }
    }
    arena.sum(&terms)
}

/// The rotation by the expression `angle` about the fixed unit `axis` (Rodrigues' formula):
/// `R = cos·I + sin·[axis]× + (1 - cos)·axis axisᵀ`. For a coordinate axis the structural zeros
/// and ones fall out exactly.
pub fn axis_rotation(arena: &mut Arena, axis: [f64; 3], angle: Id) -> Matrix {
    let c = arena.cos(angle);
    let s = arena.sin(angle);
    let one = arena.one();
    let [x, y, z] = axis;
    let skew = [[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]];
    [0, 1, 2].map(|i| {
        [0, 1, 2].map(|j| {
            let kk = axis[i] * axis[j];
            let delta = if i == j { 1.0 } else { 0.0 };
            arena.linear_combination(&[(c, delta - kk), (s, skew[i][j]), (one, kk)])
        })
    })
}
