// Kernels over row-major bit grids: `rows` rows of `words` 64-bit words; bit
// c of a row is column c. Occlusion propagation is a dilation along the rows
// (the lane's s direction), done with whole-word ORs.
#pragma once

#include <cstdint>

namespace umbra::kernels {

// out[r] = OR of in[r-k .. r] (forward along s), for r in [0, rows); and the
// k rows that pass beyond the end: overflow[o] = OR of in[rows+o-k .. rows-1]
// for o in [0, k) (overflow may be null). O(rows * words * log k).
void dilate_forward(const std::uint64_t* in, int rows, int words, int k, std::uint64_t* out, std::uint64_t* overflow);
// Backward (towards s = 0): out[r] = OR of in[r .. r+k]; overflow[o] = the
// rows that pass before the start, o = 0 the nearest to the start.
void dilate_backward(const std::uint64_t* in, int rows, int words, int k, std::uint64_t* out, std::uint64_t* overflow);
// OR a k-column spread within each row (both directions), cols valid bits.
void spread_lateral(std::uint64_t* bits, int rows, int words, int cols, int k);

// a = a & ~b & valid, word by word.
void and_not_and(std::uint64_t* a, const std::uint64_t* b, const std::uint64_t* valid, std::size_t n);
// Sum of weights of set bits (cell i of row r at weight[r * cols + i]).
// row_total (may be null): per row, the sum of its weights, used for rows
// whose bits are all set (dense sets such as the visible cells cost O(1) per
// full row instead of one dependent add per bit).
double weighted_sum(const std::uint64_t* bits, const float* weight, int rows, int cols, int words,
                    const double* row_total = nullptr);
double weighted_sum_and(const std::uint64_t* a, const std::uint64_t* b, const float* weight, int rows, int cols,
                        int words, const double* row_total = nullptr);

}  // namespace umbra::kernels
