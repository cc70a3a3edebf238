// An Mlp's forward and backward passes over raw float buffers, without autograd: the
// learner's critic and actor steps (learner/multi_agent_ddpg.cc), where LibTorch's per-op
// dispatch, graph building and allocations cost as much as the GEMMs of these small networks
// (1024 x 69 x 64). The GEMMs go straight to the BLAS that LibTorch calls (OpenBLAS once
// installed); the rest are single loops. Same maths as MlpImpl::forward and its backward.
#ifndef RMARL_MODELS_DENSE_H_
#define RMARL_MODELS_DENSE_H_

#include <cstdint>
#include <vector>

#include "models/networks.h"

namespace rmarl::models {

// Row-major C[m x n] = alpha * op(A) * op(B) + beta * C, op(X) = X^T when trans_x; lda, ldb
// and ldc are row strides. Calls the Fortran BLAS sgemm.
void Gemm(bool trans_a, bool trans_b, int64_t m, int64_t n, int64_t k, float alpha, const float* a,
          int64_t lda, const float* b, int64_t ldb, float beta, float* c, int64_t ldc);

// h <- max(h, 0), and the ReLU's backward g <- g * (h > 0), in place over `count` floats.
void ReluInPlace(float* h, int64_t count);
void MaskInPlace(float* g, const float* h, int64_t count);

// One forward pass kept for its backward: the input (not owned) and the hidden activations
// after ReLU; g1, g2 are the backward's scratch. Reused pass after pass without reallocating.
struct MlpTape {
  const float* x = nullptr;
  int64_t ldx = 0, rows = 0;
  std::vector<float> h1, h2, g1, g2;
};

// y [rows x out] = net(x), x [rows x in] with row stride ldx (>= in, else invalid_argument).
// The tape keeps the pass.
void MlpForward(const MlpImpl& net, const float* x, int64_t ldx, int64_t rows, float* y,
                MlpTape* tape);

// The backward of the tape's pass for the output gradient gy [rows x out]:
// - weights: net's parameter gradients, written over net.flat_grad() (no ZeroGrad needed);
// - gx (if not null): the gradient of input columns [col, col + width) into gx [rows x width].
void MlpBackward(MlpImpl& net, MlpTape& tape, const float* gy, bool weights, int64_t col,
                 int64_t width, float* gx);

}  // namespace rmarl::models

#endif  // RMARL_MODELS_DENSE_H_
