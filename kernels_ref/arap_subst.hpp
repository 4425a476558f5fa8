// Sparse substitution with many right-hand sides: the triangular solves of the ARAP global step (the
// forward and backward solves with a sparse Cholesky factor, the permutation folded in), CPU reference.
//
// Rows are processed in order r = 0 .. rows−1; row r has the off-diagonal entries e in [end_{r−1}, end_r)
// (end_{−1} = 0) and computes, for every column c < k of the row-major matrices b and x,
//     x[out_r][c] = (b[in_r][c] − Σ_e val_e · x[col_e][c]) · inv_diag_r,
// where every col_e is the out row of an earlier row (so x is read only where already written).
//   forward  L y = P b:   in_r = perm_r, out_r = r,      entries (L_rj, j),        inv_diag = 1 / L_rr
//   backward Lᵀ z = y, x = Pᵀ z:   in_r = r, out_r = perm_r, entries (L_jr, perm_j), rows n−1 down to 0
// Extra rows with inv_diag = 1 evaluate b − (sparse row)·x, e.g. the hard constraints' residuals.
//
// Packed as 32-bit words, the layout of the Vulkan kernel: rows[4r .. 4r+3] = (end_r, in_r, out_r,
// bits of inv_diag_r), entries[2e], entries[2e+1] = (bits of val_e, col_e).
#pragma once
#include <cstdint>

namespace ratbody::ref {

void arap_subst(uint32_t rows, uint32_t k, const uint32_t* row_words, const uint32_t* entry_words, const float* b,
                float* x);

}  // namespace ratbody::ref
