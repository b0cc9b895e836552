//! Unrolled `H = Lᵀ D L` factorization and solves, skipping the structural zeros of `H`.
//!
//! Elimination runs from the last coordinate to the first (Featherstone's LTDL order). For a
//! tree, whose coordinates are numbered parents before children, the entries a column's
//! elimination touches are already non-zero, so nothing fills in and the arms of a platform
//! never meet. The pattern is simulated at generation time, so any fill-in that does occur in
//! another model is still handled. A solve skips the entries of its right-hand side that are
//! structurally zero, and whatever stays zero from them.

use rustc_hash::FxHashMap as HashMap;

use super::Context;
use super::ir::{Assign, Binding, Expr, Index, Name, Op, Place, Statement};
use super::schedule::Schedule;
use crate::expr::Id;

/// The factors `L` and `D⁻¹` of a symmetric matrix, as the names the emitted code gives them.
pub(super) struct Factorization {
    /// `pattern[i][j]` (lower triangle, `j <= i`): non-zero in `H` or after fill-in.
    pattern: Vec<Vec<bool>>,
    /// The local of each entry of `H` as it is eliminated, of `L`, of `D⁻¹` and of the solution:
    /// asked of the function's allocator (as `h_i_j`, `l_k_i`, `inv_d_k`, `x_i`), so they never
    /// meet a name of the user's.
    names: HashMap<(Factor, usize, usize), Name>,
}

/// The kinds of local a factorization and its solves write.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
enum Factor {
    /// An entry of `H`, updated in place.
    H,
    /// An entry of `L`.
    L,
    /// An entry of `D⁻¹`.
    InvD,
    /// An entry of the solution.
    X,
}

impl Factorization {
    /// Code that factors `matrix` into `l_k_i` and `inv_d_k`.
    pub(super) fn emit(
        ctx: &Context,
        schedule: &Schedule,
        matrix: &[Vec<Id>],
    ) -> (Factorization, Vec<Statement>) {
        let n = matrix.len();
        let pattern = fill_pattern(ctx, matrix);
        let f = Factorization {
            names: local_names(&pattern, schedule),
            pattern,
        };
        let pattern = &f.pattern;
        let (h, l, inv_d) = (|i, j| f.h(i, j), |k, i| f.l(k, i), |k| f.inv_d(k));
        let mut code = Vec::new();
        // The lower triangle, updated in place as columns are eliminated.
        let updated = |i: usize, j: usize| (i + 1..n).any(|k| pattern[k][i] && pattern[k][j]);
        for i in 0..n {
            for j in 0..=i {
                if !pattern[i][j] {
                    continue;
                }
                let name = h(i, j);
                let value = if ctx.arena.is_zero(matrix[i][j]) {
                    Expr::number(0.0)
                } else {
                    schedule.expr(ctx, matrix[i][j])
                };
                let binding = Binding {
                    name,
                    mutable: updated(i, j),
                };
                code.push(Statement::Let(vec![binding], value));
            }
        }
        for k in (0..n).rev() {
            let (hkk, inv) = (h(k, k), inv_d(k));
            code.push(Statement::bind(
                &inv,
                Expr::number(1.0).then(Op::Div, Expr::local(&hkk)),
            ));
            let ancestors: Vec<usize> = (0..k).rev().filter(|&i| pattern[k][i]).collect();
            for &i in &ancestors {
                let (lki, hki) = (l(k, i), h(k, i));
                let value = Expr::local(&hki).then(Op::Mul, Expr::local(&inv));
                code.push(Statement::bind(&lki, value));
                for &j in ancestors.iter().filter(|&&j| j <= i) {
                    code.push(update(&h(i, j), Assign::Sub, product(&lki, &h(k, j))));
                }
            }
        }
        (f, code)
    }

    fn name(&self, kind: Factor, i: usize, j: usize) -> Name {
        self.names[&(kind, i, j)].clone()
    }

    /// Entry `(i, j)` of `H` (either triangle) as it is eliminated.
    fn h(&self, i: usize, j: usize) -> Name {
        self.name(Factor::H, i.max(j), i.min(j))
    }

    fn l(&self, k: usize, i: usize) -> Name {
        self.name(Factor::L, k, i)
    }

    fn inv_d(&self, k: usize) -> Name {
        self.name(Factor::InvD, k, k)
    }

    fn x(&self, i: usize) -> Name {
        self.name(Factor::X, i, i)
    }

    /// Code that solves `H x = rhs` with the factors and hands each `x_i` to `write`;
    /// `rhs[i] = None` is a structural zero, and so is any `x_i` that only zeros reach, which
    /// `write` is not called for.
    pub(super) fn solve(
        &self,
        rhs: &[Option<Expr>],
        write: impl Fn(usize, &Name) -> Statement,
    ) -> Solved {
        let n = rhs.len();
        let mut s = Solving {
            factors: self,
            code: Vec::new(),
            non_zero: rhs.iter().map(Option::is_some).collect(),
        };
        let (x, l, inv_d) = (|i| self.x(i), |k, i| self.l(k, i), |k| self.inv_d(k));
        // Every non-zero x_i is scaled by D⁻¹ below, so every one is mutable.
        for (i, value) in rhs.iter().enumerate() {
            if let Some(value) = value {
                s.code
                    .push(Statement::Let(vec![Binding::mutable(&x(i))], value.clone()));
            }
        }
        // Lᵀ D L x = b: back through Lᵀ, scale by D⁻¹, forward through L.
        // Whatever this sweep reaches is scaled below, so it is mutable.
        for k in (0..n).rev() {
            for i in (0..k).rev().filter(|&i| self.pattern[k][i]) {
                if s.non_zero[k] {
                    s.subtract(i, k, l(k, i), true);
                }
            }
        }
        for k in (0..n).filter(|&k| s.non_zero[k]) {
            s.code
                .push(update(&x(k), Assign::Mul, Expr::local(&inv_d(k))));
        }
        for (k, row) in self.pattern.iter().enumerate() {
            let sources: Vec<usize> = (0..k).filter(|&i| row[i] && s.non_zero[i]).collect();
            for (m, &i) in sources.iter().enumerate() {
                s.subtract(k, i, l(k, i), m + 1 < sources.len());
            }
        }
        for k in (0..n).filter(|&k| s.non_zero[k]) {
            s.code.push(write(k, &x(k)));
        }
        Solved {
            code: s.code,
            zeros: (0..n).filter(|&k| !s.non_zero[k]).collect(),
        }
    }
}

impl Factorization {
    /// Code that solves `H X = M` for every column of the `DOF`-column matrix `out` at once, in
    /// place: `out` holds `M` and is overwritten with `X`. One loop over the columns `j`, its
    /// body the whole solve of column `j` in locals `x_i`: the compiler runs it on several
    /// columns at a time in vector registers, each `x_i` loaded and stored once, where a row
    /// operation per step would load and store two rows. The columns' own structural zeros
    /// are not skipped.
    pub(super) fn solve_columns(&self, out: &'static str) -> Vec<Statement> {
        let n = self.pattern.len();
        let (x, l, inv_d) = (|i| self.x(i), |k, i| self.l(k, i), |k| self.inv_d(k));
        let mut body = Vec::new();
        // Every x_i is scaled by D⁻¹, so every one is mutable.
        let column = |i| vec![Index::At(i), Index::Column];
        for i in 0..n {
            let value = Expr::element(out, column(i));
            body.push(Statement::Let(vec![Binding::mutable(&x(i))], value));
        }
        // Lᵀ D L x = m: back through Lᵀ, scale by D⁻¹, forward through L (as [`solve`]).
        for k in (0..n).rev() {
            for i in (0..k).rev().filter(|&i| self.pattern[k][i]) {
                body.push(update(&x(i), Assign::Sub, product(&l(k, i), &x(k))));
            }
        }
        for k in 0..n {
            body.push(update(&x(k), Assign::Mul, Expr::local(&inv_d(k))));
        }
        for (k, pattern_row) in self.pattern.iter().enumerate() {
            for i in (0..k).filter(|&i| pattern_row[i]) {
                body.push(update(&x(k), Assign::Sub, product(&l(k, i), &x(i))));
            }
        }
        for i in 0..n {
            body.push(Statement::store(out, column(i), Expr::local(&x(i))));
        }
        vec![Statement::ColumnLoop(body)]
    }
}

impl Factorization {
    /// Code that stores the factors in the `DOF` x `DOF` matrix `out`: `L` below the diagonal
    /// (`out[k][i]`, `i < k`, structural zeros included), `D⁻¹` on it, zeros above, so that
    /// `H x = b` is solved by `x_i -= out[k][i] x_k` for `k` from the last down to each `i < k`,
    /// `x_k *= out[k][k]`, then `x_k -= out[k][i] x_i` for `k` from the first up.
    pub(super) fn store(&self, out: &'static str) -> Vec<Statement> {
        let n = self.pattern.len();
        let mut code = Vec::new();
        for k in 0..n {
            for i in 0..n {
                let value = if i == k {
                    Expr::local(&self.inv_d(k))
                } else if i < k && self.pattern[k][i] {
                    Expr::local(&self.l(k, i))
                } else {
                    Expr::number(0.0)
                };
                code.push(Statement::store(
                    out,
                    vec![Index::At(k), Index::At(i)],
                    value,
                ));
            }
        }
        code
    }
}

/// A solve's code.
pub(super) struct Solved {
    pub(super) code: Vec<Statement>,
    /// The entries of the solution that are structural zeros (never written).
    pub(super) zeros: Vec<usize>,
}

/// A solve being written: its statements and which `x_i` are not structurally zero.
struct Solving<'f> {
    factors: &'f Factorization,
    code: Vec<Statement>,
    non_zero: Vec<bool>,
}

impl Solving<'_> {
    /// `x_target -= l · x_source`, or its first value when `x_target` was still zero (mutable
    /// when it changes again later).
    fn subtract(&mut self, target: usize, source: usize, l: Name, changes_later: bool) {
        let (xt, xs) = (self.factors.x(target), self.factors.x(source));
        if self.non_zero[target] {
            self.code.push(update(&xt, Assign::Sub, product(&l, &xs)));
        } else {
            let binding = Binding {
                name: xt,
                mutable: changes_later,
            };
            let value = product(&l, &xs).minus();
            self.code.push(Statement::Let(vec![binding], value));
            self.non_zero[target] = true;
        }
    }
}

/// `a * b` of two locals.
fn product(a: &Name, b: &Name) -> Expr {
    Expr::local(a).then(Op::Mul, Expr::local(b))
}

/// `local op= value`.
fn update(local: &Name, op: Assign, value: Expr) -> Statement {
    Statement::Assign(Place::Local(local.clone()), op, value)
}

/// The locals of a factorization with `pattern` and of its solves, in a fixed order.
fn local_names(
    pattern: &[Vec<bool>],
    schedule: &Schedule,
) -> HashMap<(Factor, usize, usize), Name> {
    let n = pattern.len();
    let mut names = HashMap::default();
    let mut add = |kind: Factor, i: usize, j: usize, wanted: String| {
        names.insert((kind, i, j), schedule.fresh_name(&wanted));
    };
    for (i, row) in pattern.iter().enumerate() {
        for j in (0..=i).filter(|&j| row[j]) {
            add(Factor::H, i, j, format!("h_{i}_{j}"));
        }
    }
    for k in (0..n).rev() {
        add(Factor::InvD, k, k, format!("inv_d_{k}"));
        for i in (0..k).rev().filter(|&i| pattern[k][i]) {
            add(Factor::L, k, i, format!("l_{k}_{i}"));
        }
    }
    for i in 0..n {
        add(Factor::X, i, i, format!("x_{i}"));
    }
    names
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
