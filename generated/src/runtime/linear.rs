//! Solving `A x = b` for a fixed-size square `A` without allocating.
//!
//! nalgebra's stack-allocated LU needs its dimension as a typenum, which code generic over a
//! `const N: usize` cannot name on stable Rust; this is Gaussian elimination with partial
//! pivoting on plain arrays instead, checked against nalgebra in the tests.

/// Solves `a x = b` by Gaussian elimination with partial pivoting; `None` when `a` is singular
/// to working precision.
pub fn solve<const N: usize>(mut a: [[f64; N]; N], mut b: [f64; N]) -> Option<[f64; N]> {
    let scale = a.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    if scale == 0.0 || !scale.is_finite() {
        return None;
    }
    for k in 0..N {
        let pivot = (k..N).max_by(|&i, &j| a[i][k].abs().total_cmp(&a[j][k].abs()))?;
        if a[pivot][k].abs() <= 1e-13 * scale {
            return None;
        }
        a.swap(k, pivot);
        b.swap(k, pivot);
        let (upper, lower) = a.split_at_mut(k + 1);
        let pivot_row = &upper[k];
        for (offset, row) in lower.iter_mut().enumerate() {
            let factor = row[k] / pivot_row[k];
            if factor == 0.0 {
                continue;
            }
            for (x, p) in row[k..].iter_mut().zip(&pivot_row[k..]) {
                *x -= factor * p;
            }
            b[k + 1 + offset] -= factor * b[k];
        }
    }
    let mut x = [0.0; N];
    for i in (0..N).rev() {
        let tail: f64 = (i + 1..N).map(|j| a[i][j] * x[j]).sum();
        x[i] = (b[i] - tail) / a[i][i];
    }
    Some(x)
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
    fn a_singular_matrix_has_no_solution() {
        let a = [[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 1.0, 1.0]];
        assert_eq!(solve(a, [1.0, 2.0, 3.0]), None);
        assert_eq!(solve([[0.0; 2]; 2], [1.0, 2.0]), None);
    }
}
