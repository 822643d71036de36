//! The caller's storage of the `_into` methods (the supervisor's per-tick
//! path allocates nothing once its buffers have their shapes).

use crate::Matrix;

/// Reuse `out`'s storage for a zero `rows x cols` matrix.
pub(crate) fn zeroed(out: &mut Matrix, rows: usize, cols: usize) {
    if out.shape() == (rows, cols) {
        out.fill(0.0);
    } else {
        *out = Matrix::zeros(rows, cols);
    }
}
