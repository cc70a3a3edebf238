#include "models/dense.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>

// The Fortran BLAS entry point (libblas.so.3; Debian's alternatives make it OpenBLAS's).
extern "C" void sgemm_(const char* transa, const char* transb, const int* m, const int* n,
                       const int* k, const float* alpha, const float* a, const int* lda,
                       const float* b, const int* ldb, const float* beta, float* c,
                       const int* ldc);

namespace rmarl::models {
namespace {

// Pointers to the six parameters (fc1, fc2, out: weight [out x in], then bias) inside a flat
// buffer laid out in parameters() order.
struct Params {
  float *w1, *b1, *w2, *b2, *w3, *b3;
};

Params Layout(float* p, const MlpOptions& o) {
  Params v;
  v.w1 = p;
  v.b1 = v.w1 + o.hidden * o.in;
  v.w2 = v.b1 + o.hidden;
  v.b2 = v.w2 + o.hidden * o.hidden;
  v.w3 = v.b2 + o.hidden;
  v.b3 = v.w3 + o.out * o.hidden;
  return v;
}

void CheckLayout(const MlpImpl& net) {
  const MlpOptions& o = net.options();
  const int64_t total = o.hidden * (o.in + 1) + o.hidden * (o.hidden + 1) + o.out * (o.hidden + 1);
  if (net.flat().numel() != total || net.ends().size() != 6) {
    throw std::logic_error("dense: the Mlp's flat buffer is not its six parameters");
  }
}

// y [rows x n] = x W^T + b: rows of b, then one GEMM accumulating onto them.
void Affine(const float* x, int64_t ldx, int64_t rows, int64_t in, const float* w, const float* b,
            int64_t n, float* y) {
  for (int64_t r = 0; r < rows; ++r) std::memcpy(y + r * n, b, n * sizeof(float));
  Gemm(false, true, rows, n, in, 1.0f, x, ldx, w, in, 1.0f, y, n);
}

// out[c] = sum over rows of g[r][c].
void ColumnSums(const float* g, int64_t rows, int64_t cols, float* out) {
  std::fill(out, out + cols, 0.0f);
  for (int64_t r = 0; r < rows; ++r) {
    const float* row = g + r * cols;
    for (int64_t c = 0; c < cols; ++c) out[c] += row[c];
  }
}

}  // namespace

void ReluInPlace(float* h, int64_t count) {
  for (int64_t k = 0; k < count; ++k) h[k] = h[k] > 0.0f ? h[k] : 0.0f;
}

void MaskInPlace(float* g, const float* h, int64_t count) {
  for (int64_t k = 0; k < count; ++k) g[k] = h[k] > 0.0f ? g[k] : 0.0f;
}

void Gemm(bool trans_a, bool trans_b, int64_t m, int64_t n, int64_t k, float alpha, const float* a,
          int64_t lda, const float* b, int64_t ldb, float beta, float* c, int64_t ldc) {
  if (m == 0 || n == 0) return;
  // Column-major BLAS sees each row-major matrix transposed: C^T = op(B)^T op(A)^T.
  const char ta = trans_a ? 'T' : 'N', tb = trans_b ? 'T' : 'N';
  const int mi = static_cast<int>(n), ni = static_cast<int>(m), ki = static_cast<int>(k);
  const int la = static_cast<int>(ldb), lb = static_cast<int>(lda), lc = static_cast<int>(ldc);
  sgemm_(&tb, &ta, &mi, &ni, &ki, &alpha, b, &la, a, &lb, &beta, c, &lc);
}

void MlpForward(const MlpImpl& net, const float* x, int64_t ldx, int64_t rows, float* y,
                MlpTape* tape) {
  CheckLayout(net);
  const MlpOptions& o = net.options();
  if (ldx < o.in) {
    throw std::invalid_argument("MlpForward: input rows of " + std::to_string(ldx) +
                                " floats for a network of input size " + std::to_string(o.in));
  }
  const Params p = Layout(net.flat().data_ptr<float>(), o);
  tape->x = x;
  tape->ldx = ldx;
  tape->rows = rows;
  tape->h1.resize(rows * o.hidden);
  tape->h2.resize(rows * o.hidden);
  Affine(x, ldx, rows, o.in, p.w1, p.b1, o.hidden, tape->h1.data());
  ReluInPlace(tape->h1.data(), rows * o.hidden);
  Affine(tape->h1.data(), o.hidden, rows, o.hidden, p.w2, p.b2, o.hidden, tape->h2.data());
  ReluInPlace(tape->h2.data(), rows * o.hidden);
  Affine(tape->h2.data(), o.hidden, rows, o.hidden, p.w3, p.b3, o.out, y);
}

void MlpBackward(MlpImpl& net, MlpTape& tape, const float* gy, bool weights, int64_t col,
                 int64_t width, float* gx) {
  CheckLayout(net);
  const MlpOptions& o = net.options();
  const int64_t rows = tape.rows, hid = o.hidden;
  const Params p = Layout(net.flat().data_ptr<float>(), o);
  const Params g = Layout(net.flat_grad().data_ptr<float>(), o);
  tape.g1.resize(rows * hid);
  tape.g2.resize(rows * hid);
  float* g1 = tape.g1.data();
  float* g2 = tape.g2.data();
  const float* h2 = tape.h2.data();
  if (o.out == 1) {  // Scalar output: an outer product and a weighted row sum, not GEMMs.
    if (weights) {
      std::fill(g.w3, g.w3 + hid, 0.0f);
      for (int64_t r = 0; r < rows; ++r) {
        for (int64_t h = 0; h < hid; ++h) g.w3[h] += gy[r] * h2[r * hid + h];
      }
      ColumnSums(gy, rows, 1, g.b3);
    }
    for (int64_t r = 0; r < rows; ++r) {
      for (int64_t h = 0; h < hid; ++h) g2[r * hid + h] = gy[r] * p.w3[h];
    }
  } else {
    if (weights) {
      Gemm(true, false, o.out, hid, rows, 1.0f, gy, o.out, h2, hid, 0.0f, g.w3, hid);
      ColumnSums(gy, rows, o.out, g.b3);
    }
    Gemm(false, false, rows, hid, o.out, 1.0f, gy, o.out, p.w3, hid, 0.0f, g2, hid);
  }
  MaskInPlace(g2, h2, rows * hid);
  if (weights) {
    Gemm(true, false, hid, hid, rows, 1.0f, g2, hid, tape.h1.data(), hid, 0.0f, g.w2, hid);
    ColumnSums(g2, rows, hid, g.b2);
  }
  Gemm(false, false, rows, hid, hid, 1.0f, g2, hid, p.w2, hid, 0.0f, g1, hid);
  MaskInPlace(g1, tape.h1.data(), rows * hid);
  if (weights) {
    Gemm(true, false, hid, o.in, rows, 1.0f, g1, hid, tape.x, tape.ldx, 0.0f, g.w1, o.in);
    ColumnSums(g1, rows, hid, g.b1);
  }
  if (gx != nullptr) {
    if (col < 0 || width < 0 || col + width > o.in) {
      throw std::out_of_range("MlpBackward: input columns outside the network's input");
    }
    Gemm(false, false, rows, width, hid, 1.0f, g1, hid, p.w1 + col, o.in, 0.0f, gx, width);
  }
}

}  // namespace rmarl::models
