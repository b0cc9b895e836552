//! Solving `A x = b` for a fixed-size square `A` without allocating.
//!
//! nalgebra's stack-allocated LU needs its dimension as a typenum, which code generic over a
//! `const N: usize` cannot name on stable Rust; this is Gaussian elimination with partial
//! pivoting on plain arrays instead, checked against nalgebra in the tests.
//!
//! Written by hand: in this crate only `src/models/` is generated.

/// Solves `a x = b` by Gaussian elimination with partial pivoting; `None` when `a` is singular
/// to working precision.
pub fn solve<const N: usize>(mut a: [[f64; N]; N], mut b: [f64; N]) -> Option<[f64; N]> {
    eliminate_rows(a.as_flattened_mut(), N, &mut b).then_some(b)
}

/// [`solve`] in place on a row-major `n` x `n` matrix (`b` becomes `x`); false when singular.
/// One copy for every size (see [`factor_rows`]).
#[inline(never)]
fn eliminate_rows(a: &mut [f64], n: usize, b: &mut [f64]) -> bool {
    let scale = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if !(scale > 0.0 && scale.is_finite()) {
        return false;
    }
    for k in 0..n {
        let (mut pivot, mut largest) = (k, a[k * n + k].abs());
        for i in k + 1..n {
            let candidate = a[i * n + k].abs();
            if candidate > largest {
                (pivot, largest) = (i, candidate);
            }
        }
        if largest.is_nan() || largest <= 1e-13 * scale {
            return false;
        }
        if pivot != k {
            for j in 0..n {
                a.swap(k * n + j, pivot * n + j);
            }
            b.swap(k, pivot);
        }
        let (upper, lower) = a.split_at_mut((k + 1) * n);
        let pivot_row = &upper[k * n + k..k * n + n];
        let bk = b[k];
        for (row, bi) in lower.chunks_exact_mut(n).zip(&mut b[k + 1..]) {
            let factor = row[k] / pivot_row[0];
            if factor == 0.0 {
                continue;
            }
            for (x, p) in row[k..].iter_mut().zip(pivot_row) {
                *x -= factor * p;
            }
            *bi -= factor * bk;
        }
    }
    for i in (0..n).rev() {
        let row = &a[i * n..i * n + n];
        let tail = dot(&row[i + 1..], &b[i + 1..n]);
        b[i] = (b[i] - tail) / row[i];
    }
    true
}

/// `a · b` over the shorter of the two, in four partial sums: four independent chains of
/// additions, which the processor overlaps, where one running sum waits for each addition.
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut sums = [0.0; 4];
    let (a4, b4) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = a4
        .remainder()
        .iter()
        .zip(b4.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in a4.zip(b4) {
        for i in 0..4 {
            sums[i] += x[i] * y[i];
        }
    }
    (sums[0] + sums[1]) + (sums[2] + sums[3]) + tail
}

/// Solves the leading `count` x `count` block of a symmetric positive definite `a` against the
/// first `count` entries of `b` by `L D Lᵀ` ([`factor_symmetric`], [`solve_factored`]), in
/// place; `None` when the block is not positive definite to working precision. The solution is
/// in the first `count` entries of the result.
pub fn solve_symmetric<const N: usize>(
    a: &mut [[f64; N]; N],
    b: &mut [f64; N],
    count: usize,
) -> Option<[f64; N]> {
    factor_symmetric(a, count)?;
    solve_factored(a, b, count);
    Some(*b)
}

/// Factors the leading `count` x `count` block of a symmetric positive definite `a` (its lower
/// triangle read) as `L D Lᵀ` in place: unit lower `L` below the diagonal, `D` on it, no square
/// roots, no pivoting. `None` when a pivot is not above `1e-13` of the largest diagonal entry.
pub fn factor_symmetric<const N: usize>(a: &mut [[f64; N]; N], count: usize) -> Option<()> {
    factor_rows(a.as_flattened_mut(), N, count.min(N)).then_some(())
}

/// Solves `L D Lᵀ x = b` for the first `count` entries of `b`, in place, with the factors
/// [`factor_symmetric`] left in `a`.
pub fn solve_factored<const N: usize>(a: &[[f64; N]; N], b: &mut [f64; N], count: usize) {
    solve_rows(a.as_flattened(), N, b, count.min(N));
}

/// [`factor_symmetric`] on a row-major matrix whose rows are `stride` apart. One copy for every
/// size: code generic over the size, fully unrolled for each model, made some builds take
/// minutes in LLVM's loop passes.
#[inline(never)]
pub(crate) fn factor_rows(a: &mut [f64], stride: usize, count: usize) -> bool {
    let at = |i: usize, j: usize| i * stride + j;
    let scale = (0..count).fold(0.0f64, |m, i| m.max(a[at(i, i)].abs()));
    if count > 0 && !(scale > 0.0 && scale.is_finite()) {
        return false;
    }
    for j in 0..count {
        let d = a[at(j, j)]
            - (0..j)
                .map(|k| a[at(j, k)] * a[at(j, k)] * a[at(k, k)])
                .sum::<f64>();
        if d.is_nan() || d <= 1e-13 * scale {
            return false;
        }
        a[at(j, j)] = d;
        for i in j + 1..count {
            let s = a[at(i, j)]
                - (0..j)
                    .map(|k| a[at(i, k)] * a[at(j, k)] * a[at(k, k)])
                    .sum::<f64>();
            a[at(i, j)] = s / d;
        }
    }
    true
}

/// [`solve_factored`] on a row-major matrix whose rows are `stride` apart (see [`factor_rows`]).
#[inline(never)]
pub(crate) fn solve_rows(a: &[f64], stride: usize, b: &mut [f64], count: usize) {
    let at = |i: usize, j: usize| i * stride + j;
    for i in 0..count {
        b[i] -= (0..i).map(|k| a[at(i, k)] * b[k]).sum::<f64>();
    }
    for i in 0..count {
        b[i] /= a[at(i, i)];
    }
    for i in (0..count).rev() {
        b[i] -= (i + 1..count).map(|k| a[at(k, i)] * b[k]).sum::<f64>();
    }
}

/// `x = H⁻¹ x` with the factors of `H = Lᵀ D L` as
/// [`crate::Dynamics::forward_dynamics_and_factor`] stores them (`L` below the diagonal, `D⁻¹`
/// on it): back through `Lᵀ`, scaled by `D⁻¹`, forward through `L`.
#[inline(never)]
pub fn solve_with_factor<const N: usize>(factor: &[[f64; N]; N], x: &mut [f64; N]) {
    back_through_transpose(factor, x);
    for k in 0..N {
        x[k] *= factor[k][k];
    }
    forward_through(factor, x);
}

/// `x = L⁻ᵀ x`, the first third of [`solve_with_factor`]: with `w = L⁻ᵀ a` and `v = L⁻ᵀ b`,
/// `aᵀ H⁻¹ b = Σ w_k D⁻¹_k v_k`, half the work of a whole solve.
pub(crate) fn back_through_transpose<const N: usize>(factor: &[[f64; N]; N], x: &mut [f64; N]) {
    for k in (0..N).rev() {
        let xk = x[k];
        for (xi, l) in x[..k].iter_mut().zip(&factor[k][..k]) {
            *xi -= l * xk;
        }
    }
}

/// `x = L⁻¹ x`, the last third of [`solve_with_factor`].
pub(crate) fn forward_through<const N: usize>(factor: &[[f64; N]; N], x: &mut [f64; N]) {
    for k in 0..N {
        let along: f64 = factor[k][..k]
            .iter()
            .zip(&x[..k])
            .map(|(l, xi)| l * xi)
            .sum();
        x[k] -= along;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    #[test]
    fn agrees_with_nalgebra_on_random_systems() {
        let mut seed = 0x2545_F491_4F6C_DD1Du64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for _ in 0..50 {
            let a: [[f64; 7]; 7] = core::array::from_fn(|_| core::array::from_fn(|_| next()));
            let b: [f64; 7] = core::array::from_fn(|_| next());
            let x = solve(a, b).expect("a random matrix is regular");
            let reference = DMatrix::from_fn(7, 7, |i, j| a[i][j])
                .lu()
                .solve(&DVector::from_row_slice(&b))
                .unwrap();
            for i in 0..7 {
                assert!((x[i] - reference[i]).abs() < 1e-9 * (1.0 + reference[i].abs()));
            }
        }
    }

    #[test]
    fn the_symmetric_solve_agrees_with_elimination_on_a_leading_block() {
        let mut seed = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for count in 0..=6 {
            let m: [[f64; 6]; 6] = core::array::from_fn(|_| core::array::from_fn(|_| next()));
            // M Mᵀ + I is symmetric positive definite.
            let spd: [[f64; 6]; 6] = core::array::from_fn(|i| {
                core::array::from_fn(|j| {
                    (0..6).map(|k| m[i][k] * m[j][k]).sum::<f64>() + f64::from(u8::from(i == j))
                })
            });
            let b: [f64; 6] = core::array::from_fn(|_| next());
            let mut block = [[0.0; 6]; 6];
            let mut rhs = [0.0; 6];
            for i in 0..6 {
                for j in 0..6 {
                    block[i][j] = if i < count && j < count {
                        spd[i][j]
                    } else {
                        f64::from(u8::from(i == j))
                    };
                }
                rhs[i] = if i < count { b[i] } else { 0.0 };
            }
            let expected = solve(block, rhs).expect("regular");
            let mut a = spd;
            let mut x = b;
            let got = solve_symmetric(&mut a, &mut x, count).expect("positive definite");
            for i in 0..count {
                assert!((got[i] - expected[i]).abs() < 1e-12 * (1.0 + expected[i].abs()));
            }
        }
        let mut singular = [[1.0, 1.0], [1.0, 1.0]];
        assert_eq!(solve_symmetric(&mut singular, &mut [1.0, 2.0], 2), None);
    }

    #[test]
    fn a_singular_matrix_has_no_solution() {
        let a = [[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 1.0, 1.0]];
        assert_eq!(solve(a, [1.0, 2.0, 3.0]), None);
        assert_eq!(solve([[0.0; 2]; 2], [1.0, 2.0]), None);
    }
}
