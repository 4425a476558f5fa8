// Sparse substitution with many right-hand sides: the triangular solves of the ARAP global step (the
// forward and backward solves with a sparse Cholesky factor, the permutation folded in), CPU reference.
//
// The walk. Rows (steps) are processed in order r = 0 .. rows−1; row r has the off-diagonal entries e in
// [end_{r−1}, end_r) (end_{−1} = 0) and computes, for every column c < k of the row-major matrices b and x,
//     x[out_r][c] = (b[in_r][c] − Σ_e val_e · x[col_e][c]) · inv_diag_r,
// where every col_e is the out row of an earlier row (so x is read only where already written).
//   forward  L y = P b:   in_r = perm_r, out_r = r,      entries (L_rj, j),        inv_diag = 1 / L_rr
//   backward Lᵀ z = y, x = Pᵀ z:   in_r = r, out_r = perm_r, entries (L_jr, perm_j), rows n−1 down to 0
// Extra rows with inv_diag = 1 evaluate b − (sparse row)·x, e.g. the hard constraints' residuals.
// Row form, packed as 32-bit words: rows[4r .. 4r+3] = (end_r, in_r, out_r, bits of inv_diag_r),
// entries[2e], entries[2e+1] = (bits of val_e, col_e). arap_subst_rows computes it as written.
//
// The blocked form (what the kernels run). Consecutive rows are grouped kSubstBlock at a time; a block lists
// the union of the columns its rows read from earlier blocks, each once with the kSubstBlock values of its
// rows (0 where a row does not read it), and keeps the entries between its own rows apart. A kernel loads
// x[col] once per block instead of once per row — on lavapipe, where every loaded component costs the same,
// that is what a walk costs (the rat's factor: 54.5k row entries, 24.9k block columns). Per block:
//   acc_i = Σ_{union e} val_e[i] · x[col_e]                 (i < kSubstBlock, in union order)
//   x[out_i] = (b[in_i] − acc_i − Σ_{j<i} L_ij · x[out_j]) · inv_diag_i   for i < count, in order
// Words: blocks[24 q ..] = (end_q, count_q, 0, 0), in_0..3, out_0..3, bits of inv_diag_0..3,
//   bits of L_10, L_20, L_21, L_30, L_31, L_32, 0, 0   (a block of count < kSubstBlock has zeros beyond count);
// entries[8 e ..] = bits of val_e[0..3], col_e, 0, 0, 0. Union columns are in the order of the block that
// wrote them (columns no row writes last, by index), so the sums run in the order of the walk.
#pragma once
#include <cstdint>
#include <vector>

namespace ratbody::ref {

constexpr uint32_t kSubstBlock = 4;
constexpr uint32_t kSubstBlockWords = 24, kSubstEntryWords = 8;

struct ArapSubstBlocks {
  uint32_t blocks = 0;
  std::vector<uint32_t> block_words, entry_words;
  uint32_t entries() const { return static_cast<uint32_t>(entry_words.size() / kSubstEntryWords); }
};

// The blocked form of a row-form walk over x rows < x_rows, rows_per_block (1 .. kSubstBlock) rows to a block
// (fewer: the same walk with less sharing, for measuring what blocking gains). Throws std::invalid_argument
// when a row reads a row of x that no earlier row writes but a later one does, or when two rows write the
// same row of x.
ArapSubstBlocks arap_subst_blocks(uint32_t rows, const uint32_t* row_words, const uint32_t* entry_words, uint32_t x_rows,
                                  uint32_t rows_per_block = kSubstBlock);

// The walk in row form, as defined above.
void arap_subst_rows(uint32_t rows, uint32_t k, const uint32_t* row_words, const uint32_t* entry_words, const float* b,
                     float* x);

// The walk in blocked form: the twin of shaders/arap_subst.comp.
void arap_subst(uint32_t blocks, uint32_t k, const uint32_t* block_words, const uint32_t* entry_words, const float* b,
                float* x);

}  // namespace ratbody::ref
