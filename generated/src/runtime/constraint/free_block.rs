//! The block of `H` of the free coordinates (those not prescribed), factored once for the
//! hybrid dynamics and the projection.
//!
//! Written by hand: in this crate only `src/models/` is generated.

use super::{ConstraintError, ConstraintRows, MAX_ROWS};

/// The block of `H` of the free coordinates, factored `L D Lᵀ`: the free coordinates are
/// numbered `0..count` in it, in their order in the model.
pub(crate) struct FreeBlock<const N: usize> {
    factor: [[f64; N]; N],
    index: [usize; N],
    count: usize,
}

impl<const N: usize> FreeBlock<N> {
    pub(crate) fn new(h: &[[f64; N]; N], free: &[bool; N]) -> Result<Self, ConstraintError> {
        let mut block = FreeBlock {
            factor: [[0.0; N]; N],
            index: [0usize; N],
            count: 0,
        };
        block.count = free_indices(free, &mut block.index);
        let factored = factor_free_block(
            h.as_flattened(),
            N,
            &block.index[..block.count],
            block.factor.as_flattened_mut(),
        );
        if !factored {
            return Err(ConstraintError::SingularMassMatrix);
        }
        Ok(block)
    }

    /// The model's index of each free coordinate.
    pub(crate) fn coordinates(&self) -> &[usize] {
        &self.index[..self.count]
    }

    /// `x = H_ff⁻¹ x` on the first `count` entries.
    pub(crate) fn solve(&self, x: &mut [f64; N]) {
        crate::runtime::linear::solve_rows(self.factor.as_flattened(), N, x, self.count);
    }

    /// The constraint rows restricted to the free coordinates (in the block's numbering), and
    /// `H_ff⁻¹` times each.
    pub(super) fn rows(
        &self,
        rows: &ConstraintRows<N>,
    ) -> (ConstraintRows<N>, [[f64; N]; MAX_ROWS]) {
        let mut free_rows = *rows;
        let mut y = [[0.0; N]; MAX_ROWS];
        for k in 0..rows.count {
            gather(
                &rows.jacobian[k],
                self.coordinates(),
                &mut free_rows.jacobian[k],
            );
            y[k] = free_rows.jacobian[k];
            self.solve(&mut y[k]);
        }
        (free_rows, y)
    }
}

// The helpers below take slices, so there is one copy of each for every model size: generic
// over the size, these index-compacting loops sent LLVM's loop unroller into minutes of
// analysis for each model that instantiated them.

/// The indices `free` marks, in order, into `index`; how many.
#[inline(never)]
fn free_indices(free: &[bool], index: &mut [usize]) -> usize {
    let mut count = 0;
    for (i, _) in free.iter().enumerate().filter(|(_, f)| **f) {
        index[count] = i;
        count += 1;
    }
    count
}

/// The block of the row-major `n` x `n` matrix `h` on the coordinates `index`, `L D Lᵀ`-factored
/// into the row-major `factor` (same size as `h`); false when not positive definite.
#[inline(never)]
fn factor_free_block(h: &[f64], n: usize, index: &[usize], factor: &mut [f64]) -> bool {
    for (r, &i) in index.iter().enumerate() {
        for (s, &j) in index.iter().enumerate() {
            factor[r * n + s] = h[i * n + j];
        }
    }
    crate::runtime::linear::factor_rows(factor, n, index.len())
}

/// `to = from` at the coordinates `index` (`to[r] = from[index[r]]`), zero after them.
#[inline(never)]
fn gather(from: &[f64], index: &[usize], to: &mut [f64]) {
    to.fill(0.0);
    for (t, &i) in to.iter_mut().zip(index) {
        *t = from[i];
    }
}
