//! Base (identifiable) parameters: the combinations of the standard parameters `π` that the
//! motion determines.
//!
//! Some columns of the regressor are identically zero (a link's inertia about an axis its joint
//! never turns it about, on a fixed base) and others are linear combinations of earlier ones
//! (the classic grouping: a link's mass moves to its parent's inertia). The generator finds them
//! numerically: `Y` is evaluated at random states (inputs uniform in [-1, 1], the model's
//! geometry), stacked, and its columns taken in order, each kept when its residual after Gram–
//! Schmidt against the kept ones (twice, for orthogonality) is above `RANK_TOLERANCE` of its norm.
//! A dropped column is the least-squares combination of the kept ones, so
//! `Y π = Y_base β` with `β_b = π_b + Σ_d X_bd π_d`. The coefficients `X` depend on the model's
//! geometry (lengths, axes), which is fixed at its values here: the base parameters are those of
//! this geometry. The combination comes from the same Gram–Schmidt (a QR factorization of the
//! kept columns). Coefficients within 1e-9 of a simple fraction or a 10-digit decimal are
//! written as that number.

use crate::expr::{Arena, Id, Symbol};

/// A dropped column's residual is below this fraction of its norm. Exact dependencies leave a
/// residual of rounding size (1e-15 to 1e-13 relative, seen on the bundled models); the
/// smallest independent residuals seen are above 1e-4. The gap is reported.
pub const RANK_TOLERANCE: f64 = 1e-8;

/// Random states stacked, beyond what the column count needs.
const EXTRA_STATES: usize = 8;

/// The base parameters of a regressor.
pub struct BaseParameters {
    /// The standard parameters kept, in order: column `b` of the base regressor is column
    /// `kept[b]` of `Y`.
    pub kept: Vec<usize>,
    /// For each base parameter, the standard parameters it groups with their coefficients (its
    /// own first, with 1).
    pub combinations: Vec<Vec<(usize, f64)>>,
    /// The standard parameters whose columns are identically zero: they have no effect.
    pub zero: Vec<usize>,
    /// The smallest relative residual of a kept column and the largest of a dropped one.
    pub gap: (f64, f64),
}

/// The base parameters of the regressor `columns` (N rows of P entries), with `params` the
/// values of the model's parameters.
pub fn find(
    arena: &Arena,
    columns: &[Vec<Id>],
    params: &[f64],
    n: usize,
    corners: usize,
) -> BaseParameters {
    let p = columns.first().map_or(0, Vec::len);
    let states = p.div_ceil(n.max(1)) + EXTRA_STATES;
    // W: one row per (state, coordinate), one column per parameter.
    let mut w: Vec<Vec<f64>> = vec![Vec::with_capacity(states * n); p];
    let mut seed = 0x9E37_79B9_7F4A_7C15u64;
    let mut uniform = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        2.0 * ((seed >> 11) as f64 / (1u64 << 53) as f64) - 1.0
    };
    for _ in 0..states {
        let inputs: Vec<[f64; 4]> = (0..n)
            .map(|_| [uniform(), uniform(), uniform(), 0.0])
            .collect();
        let road: Vec<[f64; 2]> = (0..corners).map(|_| [0.1 * uniform(), uniform()]).collect();
        let values = arena.eval_all(&|s| match s {
            Symbol::Coordinate(i) => inputs[i][0],
            Symbol::Speed(i) => inputs[i][1],
            Symbol::Acceleration(i) => inputs[i][2],
            Symbol::Road(i) => road[i][0],
            Symbol::RoadRate(i) => road[i][1],
            Symbol::Param(i) => params.get(i).copied().unwrap_or(0.0),
            Symbol::Force(_) => 0.0,
        });
        for row in columns {
            for (k, &id) in row.iter().enumerate() {
                w[k].push(values[id.index()]);
            }
        }
    }
    let largest = w.iter().map(|c| norm(c)).fold(0.0f64, f64::max);
    // Gram-Schmidt, twice against the basis, keeps the coefficients too: `W_kept = Q R` with
    // `R` upper triangular, and a dropped column's projection onto `Q`, from which its
    // least-squares combination of the kept columns is `R⁻¹ Qᵀ w`.
    let mut basis: Vec<Vec<f64>> = Vec::new();
    let mut r: Vec<Vec<f64>> = Vec::new();
    let (mut kept, mut zero, mut dropped) = (Vec::new(), Vec::new(), Vec::new());
    let (mut smallest_kept, mut largest_dropped) = (f64::INFINITY, 0.0f64);
    for (k, column) in w.iter().enumerate() {
        let size = norm(column);
        if size <= 1e-14 * largest {
            zero.push(k);
            continue;
        }
        let mut residual = column.clone();
        let mut along = vec![0.0; basis.len()];
        for _ in 0..2 {
            for (b, a) in basis.iter().zip(&mut along) {
                let c = dot(&residual, b);
                *a += c;
                for (x, y) in residual.iter_mut().zip(b) {
                    *x -= c * y;
                }
            }
        }
        let left = norm(&residual) / size;
        if left > RANK_TOLERANCE {
            smallest_kept = smallest_kept.min(left);
            let scale = norm(&residual);
            basis.push(residual.iter().map(|x| x / scale).collect());
            along.push(scale);
            r.push(along);
            kept.push(k);
        } else {
            largest_dropped = largest_dropped.max(left);
            dropped.push((k, along));
        }
    }
    let combinations = combine(&r, &kept, &dropped);
    BaseParameters {
        kept,
        combinations,
        zero,
        gap: (smallest_kept, largest_dropped),
    }
}

/// For each kept column, itself and the dropped columns it absorbs: the least-squares `x` of
/// `w_d = W_kept x` for each dropped column, `R x = Qᵀ w_d` solved backwards. `r[j]` is column
/// `j` of `R` (its entries down to the diagonal); `dropped` holds each dropped column's
/// `Qᵀ w_d`.
fn combine(
    r: &[Vec<f64>],
    kept: &[usize],
    dropped: &[(usize, Vec<f64>)],
) -> Vec<Vec<(usize, f64)>> {
    let mut out: Vec<Vec<(usize, f64)>> = kept.iter().map(|&k| vec![(k, 1.0)]).collect();
    for (d, along) in dropped {
        let mut x = along.clone();
        for j in (0..x.len()).rev() {
            x[j] /= r[j][j];
            for i in 0..j {
                x[i] -= r[j][i] * x[j];
            }
        }
        for (j, &coefficient) in x.iter().enumerate() {
            let c = simple(coefficient);
            if c != 0.0 {
                out[j].push((*d, c));
            }
        }
    }
    out
}

/// `x` as a fraction with a denominator up to 64, or else as a decimal of 10 significant
/// digits, when it is within 1e-9 of one (the model's lengths are decimals, their products
/// too); zero when below 1e-12.
fn simple(x: f64) -> f64 {
    if x.abs() < 1e-12 {
        return 0.0;
    }
    let close = |y: f64| (x - y).abs() <= 1e-9 * x.abs().max(1.0);
    for denominator in 1..=64 {
        let fraction = (x * denominator as f64).round() / denominator as f64;
        if close(fraction) {
            return fraction;
        }
    }
    let decimal: f64 = format!("{x:.9e}").parse().unwrap_or(x);
    if close(decimal) { decimal } else { x }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// `β_b = Σ c π_k` as expressions of the model's parameters, from the standard parameters'.
pub fn expressions(arena: &mut Arena, base: &BaseParameters, standard: &[Id]) -> Vec<Id> {
    base.combinations
        .iter()
        .map(|terms| {
            let weighted: Vec<(Id, f64)> = terms.iter().map(|&(k, c)| (standard[k], c)).collect();
            arena.linear_combination(&weighted)
        })
        .collect()
}
