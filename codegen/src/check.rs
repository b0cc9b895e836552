//! Numeric checks of the derived equations, before anything is emitted.
//!
//! Validation sees one value at a time; some mistakes only show in the equations: a joint that
//! moves no inertia (a revolute joint about the axis of a rod with no moment about it and
//! nothing beyond) makes `H` singular, and the forward dynamics would divide by zero. So `H` is
//! evaluated at a few pseudo-random states, with the model's values, and factored; a coordinate
//! whose pivot vanishes is named. Values that folding or merging made non-finite are named too,
//! since no Rust literal can hold them.

use std::ops::Range;

use crate::derivation::Derivation;
use crate::diagnostic::SourceError;
use crate::expr::Symbol;
use crate::model::{Model, ModelError};

/// States at which `H` is factored.
const STATES: usize = 3;

/// A pivot at most this fraction of its diagonal entry is zero: the coordinate's inertia is
/// all explained by the coordinates before it. Relative to the entry itself, so that a light
/// link on a heavy platform is not mistaken for none.
const SINGULAR: f64 = 1e-12;

/// Fails, located in `text`, when `H` is singular at every sampled state or a parameter value
/// is not finite.
pub fn derived_equations(
    text: &str,
    path: &str,
    model: &Model,
    d: &Derivation,
) -> Result<(), ModelError> {
    let located = |span: Range<usize>, message: String| {
        ModelError::Invalid(Box::new(SourceError::new(text, path, span, message)))
    };
    if let Some(p) = d.params.list().iter().find(|p| !p.value.is_finite()) {
        let message = format!(
            "the value of `{}` ({}) is {} once the model's values are combined: use values of a physical size",
            p.name, p.doc, p.value
        );
        return Err(crate::model::located_at_key(text, path, "name", message));
    }
    if d.arena.has_non_finite() {
        let message = "a product or sum of the model's values overflows to a number that is not finite once folded; use values of a physical size";
        return Err(crate::model::located_at_key(
            text,
            path,
            "bake_parameters",
            message.to_string(),
        ));
    }
    let mut weakest: Option<usize> = None;
    for k in 0..STATES {
        match singular_coordinate(model, d, k) {
            None => return Ok(()),
            Some(i) => weakest = Some(i),
        }
    }
    let i = weakest.unwrap_or(0);
    let name = &model.coordinate_names()[i];
    let span = model.coordinate_spans.get(i).cloned().unwrap_or(0..0);
    Err(located(
        span,
        format!(
            "coordinate `{name}` moves no inertia: the mass matrix H is singular (not positive definite) at every state tried, so the forward dynamics cannot be solved; give the link it moves (or a link beyond it) mass or a moment of inertia about its axis"
        ),
    ))
}

/// The first coordinate whose pivot vanishes when `H` is factored at the `k`-th sample state,
/// `None` when `H` is positive definite there.
fn singular_coordinate(model: &Model, d: &Derivation, k: usize) -> Option<usize> {
    let q = sample_state(model, d.dof, k);
    let params = d.params.list();
    // Every node of the arena is evaluated, the regressor's placeholder parameters (beyond the
    // table, see codegen::regressor) among them: they count as zero.
    let values = d.arena.eval_all(&|s| match s {
        Symbol::Coordinate(i) => q[i],
        Symbol::Param(i) => params.get(i).map_or(0.0, |p| p.value),
        _ => 0.0,
    });
    let n = d.dof;
    let mut h: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| values[d.mass_matrix[i][j].index()])
                .collect()
        })
        .collect();
    // Cholesky from the first coordinate outwards, so that the blame falls on the coordinate
    // farther from the base.
    for j in 0..n {
        let diagonal = h[j][j];
        let pivot = diagonal - (0..j).map(|m| h[j][m] * h[j][m]).sum::<f64>();
        // Written so that a NaN pivot counts as singular too.
        if pivot.is_nan() || pivot <= SINGULAR * diagonal.abs() {
            return Some(j);
        }
        let root = pivot.sqrt();
        h[j][j] = root;
        for i in j + 1..n {
            let dot: f64 = (0..j).map(|m| h[i][m] * h[j][m]).sum();
            h[i][j] = (h[i][j] - dot) / root;
        }
    }
    None
}

/// A pseudo-random configuration, the same on every run: positions and joint angles in
/// [-1, 1], the platform's middle Euler angle kept away from its singularity.
fn sample_state(model: &Model, n: usize, k: usize) -> Vec<f64> {
    let mut seed = 0x9e37_79b9_7f4a_7c15_u64.wrapping_mul(k as u64 + 1);
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let mut q: Vec<f64> = (0..n).map(|_| next()).collect();
    if let Some(platform) = &model.platform {
        let [a, _, c] = platform.euler_order.0;
        // Tait-Bryan orders are singular at ±π/2, proper Euler orders at 0 and π.
        q[4] = if a == c { 1.2 + 0.3 * q[4] } else { 0.4 * q[4] };
    }
    q
}
