//! Unrolled `H = Lᵀ D L` factorization and solve, skipping the structural zeros of `H`.
//!
//! Elimination runs from the last coordinate to the first (Featherstone's LTDL order). For a
//! tree, whose coordinates are numbered parents before children, the entries a column's
//! elimination touches are already non-zero, so nothing fills in and the arms of a platform
//! never meet. The pattern is simulated at generation time, so any fill-in that does occur in
//! another model is still handled.

use proc_macro2::{Ident, TokenStream};
use quote::{format_ident, quote};

use super::schedule::Schedule;
use super::{Context, OpCount, index};
use crate::expr::Id;

/// Code that solves `matrix · out = rhs` for the symmetric `matrix`, with its operation count.
pub(super) fn solve(
    ctx: &Context,
    schedule: &Schedule,
    matrix: &[Vec<Id>],
    rhs: &[Id],
    out: &Ident,
) -> (TokenStream, OpCount) {
    let n = rhs.len();
    let pattern = fill_pattern(ctx, matrix);
    let mut ops = OpCount::default();
    let mut code = Vec::new();
    let h = |i: usize, j: usize| format_ident!("h_{}_{}", i.max(j), i.min(j));
    let l = |k: usize, i: usize| format_ident!("l_{k}_{i}");
    let x = |i: usize| format_ident!("x_{i}");
    let inv_d = |k: usize| format_ident!("inv_d_{k}");

    // The lower triangle, updated in place as columns are eliminated.
    let updated = |i: usize, j: usize| (i + 1..n).any(|k| pattern[k][i] && pattern[k][j]);
    for i in 0..n {
        for j in 0..=i {
            if !pattern[i][j] {
                continue;
            }
            let name = h(i, j);
            let value = if ctx.arena.is_zero(matrix[i][j]) {
                quote!(0.0)
            } else {
                schedule.expr(ctx, matrix[i][j])
            };
            code.push(if updated(i, j) {
                quote!(let mut #name = #value;)
            } else {
                quote!(let #name = #value;)
            });
        }
    }
    for k in (0..n).rev() {
        let (hkk, inv) = (h(k, k), inv_d(k));
        code.push(quote!(let #inv = 1.0 / #hkk;));
        ops.div += 1;
        let ancestors: Vec<usize> = (0..k).rev().filter(|&i| pattern[k][i]).collect();
        for &i in &ancestors {
            let (lki, hki) = (l(k, i), h(k, i));
            code.push(quote!(let #lki = #hki * #inv;));
            ops.mul += 1;
            for &j in ancestors.iter().filter(|&&j| j <= i) {
                let (hij, hkj) = (h(i, j), h(k, j));
                code.push(quote!(#hij -= #lki * #hkj;));
                ops.mul += 1;
                ops.add += 1;
            }
        }
    }
    // Lᵀ D L x = b: back through Lᵀ, scale by D⁻¹, forward through L.
    // Every x_i is scaled by D⁻¹ below, so every one is mutable.
    for (i, &b) in rhs.iter().enumerate() {
        let (name, value) = (
            x(i),
            if ctx.arena.is_zero(b) {
                quote!(0.0)
            } else {
                schedule.expr(ctx, b)
            },
        );
        code.push(quote!(let mut #name = #value;));
    }
    for k in (0..n).rev() {
        for i in (0..k).rev().filter(|&i| pattern[k][i]) {
            let (xi, xk, lki) = (x(i), x(k), l(k, i));
            code.push(quote!(#xi -= #lki * #xk;));
            ops.mul += 1;
            ops.add += 1;
        }
    }
    for k in 0..n {
        let (xk, inv) = (x(k), inv_d(k));
        code.push(quote!(#xk *= #inv;));
        ops.mul += 1;
    }
    for (k, row) in pattern.iter().enumerate() {
        for i in (0..k).filter(|&i| row[i]) {
            let (xk, xi, lki) = (x(k), x(i), l(k, i));
            code.push(quote!(#xk -= #lki * #xi;));
            ops.mul += 1;
            ops.add += 1;
        }
    }
    for k in 0..n {
        let (xk, kk) = (x(k), index(k));
        code.push(quote!(#out[#kk] = #xk;));
    }
    (quote!(#(#code)*), ops)
}

/// `pattern[i][j]` (lower triangle, `j <= i`): whether the entry is non-zero in `H` or becomes
/// non-zero during the elimination.
fn fill_pattern(ctx: &Context, matrix: &[Vec<Id>]) -> Vec<Vec<bool>> {
    let n = matrix.len();
    let mut pattern: Vec<Vec<bool>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| j <= i && !ctx.arena.is_zero(matrix[i][j]))
                .collect()
        })
        .collect();
    for k in (0..n).rev() {
        pattern[k][k] = true;
        let ancestors: Vec<usize> = (0..k).filter(|&i| pattern[k][i]).collect();
        for &i in &ancestors {
            for &j in ancestors.iter().filter(|&&j| j <= i) {
                pattern[i][j] = true;
            }
        }
    }
    pattern
}
