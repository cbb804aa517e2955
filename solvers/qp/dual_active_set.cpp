#include "dual_active_set.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <type_traits>

#include <Eigen/Cholesky>

namespace vfkit::qp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kEps = std::numeric_limits<double>::epsilon();
// A new normal whose component outside the span of the active normals (in the metric of H) is
// below this fraction of its length is treated as linearly dependent on them.
constexpr double kDependence = 1e3 * kEps;
// Proximal weight for a semidefinite H, relative to max_i H_ii (to 1 when H = 0): H + eps I has
// a condition number of at most 1e6, and a direction of zero curvature moves by |g| / eps per
// outer iteration, so it reaches the constraints that bound it in a few.
constexpr double kProximalWeight = 1e-6;
// Relative stationarity residual at which a slowly converging proximal iteration stops.
constexpr double kProximalStationarity = 1e-10;
// A step d of the proximal iteration has zero curvature when |H d|_inf is below this fraction
// of max_i H_ii |d|_inf: the rounding level of the data (Maros-Meszaros Hessians have null
// vectors to 1e-13), far below any curvature the proximal term could resolve.
constexpr double kZeroCurvature = 1e-10;
// A constraint side does not block a direction d when n'd >= -kRecession |d|_2 (unit n).
constexpr double kRecession = 1e-9;

bool is_lower_finite(double v) noexcept { return v > -kInfinity; }
bool is_upper_finite(double v) noexcept { return v < kInfinity; }

// X = L^-1 for lower-triangular L (the strict upper part of X is set to zero), in n^3/3 flops:
// a triangular solve against the identity would take n^3. `inv` holds 1 / L(i, i). Recursive on
// halves, inv([L11 0; L21 L22]) = [X11 0; -X22 L21 X11  X22], so the bulk is in Eigen's
// triangular-times-general products; T is scratch of at least n x n. Small blocks are solved
// column by column, each a forward substitution written as updates along L's contiguous
// columns (vectorised) that multiply by the reciprocal pivots instead of dividing.
void invert_lower(const Eigen::Ref<const MatrixX>& L, Eigen::Ref<MatrixX> X, Eigen::Ref<MatrixX> T,
                  const double* inv) noexcept {
  const Eigen::Index n = L.rows();
  if (n <= 24) {
    for (Eigen::Index c = 0; c < n; ++c) {
      double* x = &X(0, c);
      for (Eigen::Index i = 0; i < n; ++i) x[i] = 0.0;
      x[c] = 1.0;
      for (Eigen::Index k = c; k < n; ++k) {
        const double xk = x[k] *= inv[k];
        const double* l = L.data() + k * L.outerStride();
        for (Eigen::Index i = k + 1; i < n; ++i) x[i] -= l[i] * xk;
      }
    }
    return;
  }
  const Eigen::Index h = n / 2, r = n - h;
  invert_lower(L.topLeftCorner(h, h), X.topLeftCorner(h, h), T, inv);
  invert_lower(L.bottomRightCorner(r, r), X.bottomRightCorner(r, r), T, inv + h);
  auto Tb = T.topLeftCorner(r, h);
  Tb.noalias() = L.bottomLeftCorner(r, h) * X.topLeftCorner(h, h).triangularView<Eigen::Lower>();
  auto X21 = X.bottomLeftCorner(r, h);
  X21.noalias() = X.bottomRightCorner(r, r).triangularView<Eigen::Lower>() * Tb;
  X21 = -X21;
  X.topRightCorner(h, r).setZero();
}

// J = L^-T for lower-triangular L, upper triangular (its strict lower part is set to zero),
// formed in J's own layout (no transposed copy). J' = L^-1 solves L X = I; row k of X is
// column k of J, so forward substitution on every column at once is, for k = 0, 1, ...:
// column k is final once scaled by 1 / L(k, k), then L(i, k) times it leaves each later column
// i. The updates of one k are independent axpys along contiguous columns, so the only
// dependency chain is the n steps of k (a column-by-column substitution chains n^2 / 2 dot
// products). `inv` holds 1 / L(i, i); n^3/6 multiply-adds. Used below invert_lower()'s
// recursive size.
template <int N>
void inverse_transpose_lower(const Eigen::Ref<const MatrixX>& L, Eigen::Ref<MatrixX> J,
                             const double* __restrict inv) noexcept {
  const Eigen::Index n = N > 0 ? N : L.rows();
  for (Eigen::Index c = 0; c < n; ++c) {
    double* j = &J(0, c);
    for (Eigen::Index r = 0; r < n; ++r) j[r] = 0.0;
    j[c] = 1.0;
  }
#pragma GCC unroll 8
  for (Eigen::Index k = 0; k < n; ++k) {
    double* __restrict jk = &J(0, k);
    for (Eigen::Index r = 0; r <= k; ++r) jk[r] *= inv[k];
    const double* __restrict l = L.data() + k * L.outerStride();
#pragma GCC unroll 8
    for (Eigen::Index i = k + 1; i < n; ++i) {
      double* __restrict ji = &J(0, i);
      const double f = l[i];
      for (Eigen::Index r = 0; r <= k; ++r) ji[r] -= f * jk[r];
    }
  }
}

// Every entry of v[0, size) is +0 or -0: the bit patterns without their sign bit OR to zero. An
// integer reduction, so the compiler vectorises it, and exact (the entries are finite).
bool all_zero(const double* v, Eigen::Index size) noexcept {
  std::uint64_t bits = 0;
  for (Eigen::Index i = 0; i < size; ++i) bits |= std::bit_cast<std::uint64_t>(v[i]);
  return (bits << 1) == 0;
}

// The row loops below are compiled twice on x86-64 with GCC or Clang: for the baseline ISA and,
// chosen at load time when the processor has it, for AVX2 (the same operations in VEX encoding:
// three-operand forms and loads folded into the arithmetic, a quarter fewer instructions in the
// loop; no FMA, so every sum is rounded as in the baseline clone).
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define VFKIT_QP_AVX2_CLONE __attribute__((target_clones("avx2", "default")))
#else
#define VFKIT_QP_AVX2_CLONE
#endif

// Two doubles in one SSE register (GCC vector extension): the row loops below run over pairs of
// rows, one packed multiply and add per pair, with each row's sum formed in the same order as a
// scalar loop's (the same rounding).
using Lanes2 = double __attribute__((vector_size(16)));

Lanes2 load2(const double* p) noexcept {
  Lanes2 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

void store2(double* p, Lanes2 v) noexcept { std::memcpy(p, &v, sizeof v); }

// y[k] = scale[k] * sum_i A(k, i) x[i] for the rows k < m - m % 8 (A column-major, leading
// dimension lda), eight rows at a time in registers: one store per row instead of one per row
// and column. Returns the number of rows done.
VFKIT_QP_AVX2_CLONE
int scaled_product_blocks(const double* A, Eigen::Index lda, const double* x, int n,
                          const double* scale, int m, double* y) noexcept {
  int k = 0;
  for (; k + 8 <= m; k += 8) {
    Lanes2 r0 = {0.0, 0.0}, r1 = r0, r2 = r0, r3 = r0;
    for (int i = 0; i < n; ++i) {
      const double* c = A + i * lda + k;
      const Lanes2 xi = {x[i], x[i]};
      r0 += load2(c) * xi;
      r1 += load2(c + 2) * xi;
      r2 += load2(c + 4) * xi;
      r3 += load2(c + 6) * xi;
    }
    store2(y + k, r0 * load2(scale + k));
    store2(y + k + 2, r1 * load2(scale + k + 2));
    store2(y + k + 4, r2 * load2(scale + k + 4));
    store2(y + k + 6, r3 * load2(scale + k + 6));
  }
  return k;
}

// y[k] = scale[k] * sum_i A(k, i) x[i] for k < m: the blocks of eight rows, then pairs and a
// last row inline (a problem with fewer than eight rows makes no call).
void scaled_products(const double* A, Eigen::Index lda, const double* x, int n, const double* scale,
                     int m, double* y) noexcept {
  int k = m >= 8 ? scaled_product_blocks(A, lda, x, n, scale, m, y) : 0;
  for (; k + 2 <= m; k += 2) {
    Lanes2 r0 = {0.0, 0.0};
    for (int i = 0; i < n; ++i) r0 += load2(A + i * lda + k) * Lanes2{x[i], x[i]};
    store2(y + k, r0 * load2(scale + k));
  }
  for (; k < m; ++k) {
    double r = 0.0;
    for (int i = 0; i < n; ++i) r += A[i * lda + k] * x[i];
    y[k] = r * scale[k];
  }
}

// y[k] = sum_i A(k, i)^2 for the rows k < m - m % 8, as scaled_product_blocks().
VFKIT_QP_AVX2_CLONE
int squared_norm_blocks(const double* A, Eigen::Index lda, int n, int m, double* y) noexcept {
  int k = 0;
  for (; k + 8 <= m; k += 8) {
    Lanes2 r0 = {0.0, 0.0}, r1 = r0, r2 = r0, r3 = r0;
    for (int i = 0; i < n; ++i) {
      const double* c = A + i * lda + k;
      const Lanes2 c0 = load2(c), c1 = load2(c + 2), c2 = load2(c + 4), c3 = load2(c + 6);
      r0 += c0 * c0;
      r1 += c1 * c1;
      r2 += c2 * c2;
      r3 += c3 * c3;
    }
    store2(y + k, r0);
    store2(y + k + 2, r1);
    store2(y + k + 4, r2);
    store2(y + k + 6, r3);
  }
  return k;
}

// y[k] = sum_i A(k, i)^2 for k < m, as scaled_products().
void row_squared_norms(const double* A, Eigen::Index lda, int n, int m, double* y) noexcept {
  int k = m >= 8 ? squared_norm_blocks(A, lda, n, m, y) : 0;
  for (; k + 2 <= m; k += 2) {
    Lanes2 r0 = {0.0, 0.0};
    for (int i = 0; i < n; ++i) {
      const Lanes2 c0 = load2(A + i * lda + k);
      r0 += c0 * c0;
    }
    store2(y + k, r0);
  }
  for (; k < m; ++k) {
    double r = 0.0;
    for (int i = 0; i < n; ++i) r += A[i * lda + k] * A[i * lda + k];
    y[k] = r;
  }
}

// Below this size the Cholesky factorisation is written out: Eigen's LLT calls an
// out-of-line matrix-vector product per column, which costs more than the arithmetic.
constexpr int kSmallCholesky = 24;
// Below this size J = L^-T is formed by back substitution (inverse_transpose_lower()), above it
// by invert_lower()'s recursive blocks.
constexpr int kSmallInverse = 24;
// Up to this many working variables add_active() zeroes d2 by (at most two) plane rotations,
// which cost less than setting up a reflection there; above it the reflection is faster even
// where only two or three columns are free (measured on 7 variables: rotations for those cost
// 4-6 % of the solve).
constexpr int kMaxRotatedSize = 3;
// Up to this many dense variables the products J'n and H x are inlined loops (Eigen's
// out-of-line vectorised dot and matrix-vector product cost more than the arithmetic below it),
// and the small kernels are instantiated for each size (with_dense_size()).
constexpr int kInlineDot = 8;

// Calls kernel(std::integral_constant<int, N>()) with N = n for 1 <= n <= kInlineDot, else with
// N = 0: a kernel templated on N reads its size as the constant N when N > 0, so its loops of
// 2-8 trips are unrolled at compile time (with run-time trip counts the loop control and the
// vectorised loops' entry and exit code cost as much as the arithmetic). The triangular
// kernels (the copy of H's lower triangle, its Cholesky factor, J = L^-T, the unconstrained
// minimiser) also unroll their loop over columns (`#pragma GCC unroll 8`): the inner loops'
// trip counts, which depend on the column, then become constants too.
template <class Kernel>
decltype(auto) with_dense_size(int n, Kernel&& kernel) {
  switch (n) {
    case 1:
      return kernel(std::integral_constant<int, 1>());
    case 2:
      return kernel(std::integral_constant<int, 2>());
    case 3:
      return kernel(std::integral_constant<int, 3>());
    case 4:
      return kernel(std::integral_constant<int, 4>());
    case 5:
      return kernel(std::integral_constant<int, 5>());
    case 6:
      return kernel(std::integral_constant<int, 6>());
    case 7:
      return kernel(std::integral_constant<int, 7>());
    case 8:
      return kernel(std::integral_constant<int, 8>());
    default:
      return kernel(std::integral_constant<int, 0>());
  }
}
static_assert(kInlineDot == 8, "with_dense_size() has a case for each size up to kInlineDot");

// y.head(n) = H.topLeftCorner(n, n) x.head(n) (H column-major, contiguous), inlined up to
// kInlineDot.
void multiply_leading(const MatrixX& H, int n, const Eigen::Ref<const VectorX>& x,
                      Eigen::Ref<VectorX> y) noexcept {
  if (n > kInlineDot) {
    y.head(n).noalias() = H.topLeftCorner(n, n) * x.head(n);
    return;
  }
  with_dense_size(n, [&](auto N) {
    const int size = N() > 0 ? N() : n;
    double* __restrict yd = y.data();
    for (int r = 0; r < size; ++r) yd[r] = 0.0;
    for (int c = 0; c < size; ++c) {
      const double* __restrict hc = &H(0, c);
      const double xc = x[c];
      for (int r = 0; r < size; ++r) yd[r] += hc[r] * xc;
    }
  });
}

// d[c] = J(0:n, c)' a for c < cols (J column-major with leading dimension ld): J'n over the
// first n rows (the dense ones, or the whole working space).
template <int N>
void dense_dots(const double* __restrict J, Eigen::Index ld, const double* __restrict a, int n,
                int cols, double* __restrict d) noexcept {
  const int size = N > 0 ? N : n;
  for (int c = 0; c < cols; ++c) {
    const double* jc = J + c * ld;
    double v = 0.0;
    for (int i = 0; i < size; ++i) v += jc[i] * a[i];
    d[c] = v;
  }
}

// r(0:q) = R(0:q, 0:q)^-1 r(0:q) for upper-triangular R (column-major), by columns from the
// last, with inv[j] = 1 / R(j, j) (a multiplication on the chain from one column to the next
// instead of a division); inlined up to kInlineDot (Eigen's out-of-line triangular solve costs
// more below it).
void solve_upper(const MatrixX& R, const double* inv, int q, double* r) noexcept {
  if (q > kInlineDot) {
    R.topLeftCorner(q, q).triangularView<Eigen::Upper>().solveInPlace(Eigen::Map<VectorX>(r, q));
    return;
  }
  for (int j = q - 1; j >= 0; --j) {
    const double* rj = &R(0, j);
    const double v = r[j] *= inv[j];
    for (int i = 0; i < j; ++i) r[i] -= rj[i] * v;
  }
}

// J2 <- J2 - beta w v' with w = z + sigma J2(:, 0) (J2 = J(0:n, q:q+nfree), column-major with
// leading dimension ld; w is scratch of n): the reflection of DualActiveSet::add_active().
template <int N>
void reflect_columns(double* __restrict J2, Eigen::Index ld, const double* __restrict z,
                     double sigma, double beta, const double* __restrict v, int n, int nfree,
                     double* __restrict w) noexcept {
  const int size = N > 0 ? N : n;
  for (int r = 0; r < size; ++r) w[r] = z[r] + sigma * J2[r];
  for (int c = 0; c < nfree; ++c) {
    if (v[c] == 0.0) continue;  // P leaves the column (d2 is sparse when J is, e.g. diagonal H)
    double* __restrict jc = J2 + c * ld;
    const double f = beta * v[c];
    for (int r = 0; r < size; ++r) jc[r] -= w[r] * f;
  }
}

// The lower triangle of D(0:n, 0:n) = S(0:n, 0:n) + shift I (the factorisations read no
// other entry); returns the largest |D_ii|.
template <int N>
double copy_lower(const MatrixX& S, double shift, int n, MatrixX& D) noexcept {
  const int size = N > 0 ? N : n;
  double dmax = 0.0;
#pragma GCC unroll 8
  for (int c = 0; c < size; ++c) {
    const double* sc = &S(0, c);
    double* dc = &D(0, c);
    for (int r = c; r < size; ++r) dc[r] = sc[r];
    dc[c] += shift;
    dmax = std::max(dmax, std::abs(dc[c]));
  }
  return dmax;
}

// z = sum over first <= c < n of J(0:n, c) d[c] (J square, column-major with leading dimension
// ld): z = J2 d2 over the inactive columns.
template <int N>
void combine_columns(const double* __restrict J, Eigen::Index ld, const double* __restrict d,
                     int first, int n, double* __restrict z) noexcept {
  const int size = N > 0 ? N : n;
  for (int r = 0; r < size; ++r) z[r] = 0.0;
  for (int c = first; c < size; ++c) {
    const double* jc = J + c * ld;
    const double dc = d[c];
    for (int r = 0; r < size; ++r) z[r] += jc[r] * dc;
  }
}

// J(0:n, 0:n) = S(0:n, 0:n) (J = L^-T, upper triangular) and the unconstrained minimiser
// x = -H^-1 g = -J J' g, with d = J' g. Loops over J's contiguous columns: Eigen's out-of-line
// triangular products cost more than the arithmetic at these sizes.
template <int N>
void start_from_inverse(const MatrixX& S, MatrixX& J, const double* __restrict g, int n,
                        double* __restrict d, double* __restrict x) noexcept {
  const int size = N > 0 ? N : n;
#pragma GCC unroll 8
  for (int c = 0; c < size; ++c) {
    const double* __restrict sc = &S(0, c);
    double* __restrict jc = &J(0, c);
    double v = 0.0;
    for (int r = 0; r < size; ++r) jc[r] = sc[r];
    for (int r = 0; r <= c; ++r) v += jc[r] * g[r];
    d[c] = v;
  }
  for (int r = 0; r < size; ++r) x[r] = 0.0;
#pragma GCC unroll 8
  for (int c = 0; c < size; ++c) {
    const double* __restrict jc = &J(0, c);
    const double dc = d[c];
    for (int r = 0; r <= c; ++r) x[r] -= jc[r] * dc;
  }
}

// In-place lower Cholesky factor of the lower triangle of A (left-looking, column by column),
// and inv[c] = 1 / L(c, c). Returns -1, or the first column whose pivot is not positive (its
// value in `pivot_value`). At a compile-time size in the order of L D L': column c is reduced
// with the unscaled columns W(:, k) = L(:, k) L(k, k), A(r, c) -= (W(c, k) / d_k) W(r, k) with
// the pivots d_k = L(k, k)^2, so each column waits for one division, not a square root and a
// division; the roots and the scaling L(:, c) = W(:, c) / sqrt(d_c) follow, independent of one
// another.
template <int N>
int small_cholesky(Eigen::Ref<MatrixX> A, double* __restrict inv, double& pivot_value) noexcept {
  const Eigen::Index n = N > 0 ? N : A.rows();
  constexpr bool deferred_roots = N > 0;
#pragma GCC unroll 8
  for (Eigen::Index c = 0; c < n; ++c) {
    double* col = &A(0, c);
    for (Eigen::Index k = 0; k < c; ++k) {
      const double* ck = &A(0, k);
      // W(c, k) / d_k (inv[k] holds 1 / d_k until the last pass), or L(c, k) itself
      const double f = deferred_roots ? ck[c] * inv[k] : ck[c];
      for (Eigen::Index r = c; r < n; ++r) col[r] -= f * ck[r];
    }
    if (!(col[c] > 0.0)) {
      pivot_value = col[c];
      return static_cast<int>(c);
    }
    if constexpr (deferred_roots) {
      inv[c] = 1.0 / col[c];
    } else {
      const double pivot = std::sqrt(col[c]);
      inv[c] = 1.0 / pivot;
      col[c] = pivot;
      for (Eigen::Index r = c + 1; r < n; ++r) col[r] *= inv[c];
    }
  }
  if constexpr (deferred_roots) {
#pragma GCC unroll 8
    for (Eigen::Index c = 0; c < n; ++c) {
      double* col = &A(0, c);
      const double pivot = std::sqrt(col[c]);
      inv[c] = 1.0 / pivot;
      col[c] = pivot;
      for (Eigen::Index r = c + 1; r < n; ++r) col[r] *= inv[c];
    }
  }
  return -1;
}

}  // namespace

void DualActiveSet::configure(int n, int m) {
  n_ = n;
  m_ = m;
  sides_ = ConstraintSides(m);
  dense_idx_.assign(n, 0);
  dense_pos_.assign(n, -1);
  sep_row_.assign(n, -1);
  row_sep_first_.assign(m, -1);
  sep_next_.assign(n, -1);
  sep_list_.assign(n, 0);
  pending_.assign(n, 0);
  sep_coef_ = VectorX::Zero(n);
  sep_h_ = VectorX::Zero(n);
  sep_sqrt_ = VectorX::Zero(n);
  Ad_.setZero(m, n);
  ak_ = VectorX::Zero(n);
  row_scale_ = VectorX::Zero(m);
  row_kind_.assign(m, 0);
  bound_kind_.assign(n, 0);
  lbt_ = VectorX::Zero(n);
  ubt_ = VectorX::Zero(n);
  row_value_ = VectorX::Zero(m);
  lts_ = VectorX::Zero(m);
  uts_ = VectorX::Zero(m);
  L_ = MatrixX::Zero(n, n);
  J_ = MatrixX::Zero(n, n);
  R_ = MatrixX::Zero(n, n);
  r_inv_diag_ = VectorX::Zero(n);
  scratch_ = MatrixX::Zero(n, n);
  inv_diag_ = VectorX::Zero(n);
  gd_ = VectorX::Zero(n);
  xd_ = VectorX::Zero(n);
  x_ = VectorX::Zero(n);
  d_ = VectorX::Zero(n);
  z_ = VectorX::Zero(n);
  reflected_ = VectorX::Zero(n);
  r_ = VectorX::Zero(n);
  u_ = VectorX::Zero(n);
  grad_ = VectorX::Zero(n);
  wmap_.assign(n, -1);
  wvar_.assign(n, 0);
  act_id_.assign(n, 0);
  act_eq_.assign(n, 0);
  is_active_.assign(sides_.count(n), 0);
  warm_ids_.assign(n, 0);
  warm_count_ = 0;
  prox_g_ = VectorX::Zero(n);
  eq_g_ = VectorX::Zero(n);
  eq_rho_ = 0.0;
  xk_ = VectorX::Zero(n);
  xnext_ = VectorX::Zero(n);
  hd_ = VectorX::Zero(n);
  dg_ = VectorX::Zero(n);
  hot_valid_ = false;
  q_ = 0;
  nd_ = 0;
  neff_ = 0;
  n_sep_ = 0;
}

// Splits the variables into dense ones and separable ones, normalises the rows and classifies
// every constraint side. Returns false if a constraint can never be satisfied on its own
// (an empty row with a non-zero bound, an infinite lower bound of +inf, ...).
bool DualActiveSet::analyse(const Problem& p) noexcept {
  const MatrixX& H = p.H;
  const MatrixX& A = p.A;
  nd_ = 0;
  n_sep_ = 0;
  std::fill(row_sep_first_.begin(), row_sep_first_.end(), -1);
  // With slack links the Problem contract states the structure (coefficient -1 in its one row,
  // diagonal H): dq are dense, linked slacks separable. Without links (a QP dump), or with
  // links to nonlinear rows, every column is examined.
  bool trusted = opt_.exploit_structure && !p.slacks.empty();
  for (const SlackLink& link : p.slacks)
    trusted = trusted && !link.nonlinear && link.row >= 0 && link.row < m_;
  const int n_dq = p.shape.n_dq;
  for (int j = 0; j < n_; ++j) {
    int row = -1;
    bool separable;
    const double hjj = H(j, j) + h_shift_;
    if (trusted) {
      separable = j >= n_dq && hjj > 0.0;
      if (separable) row = p.slacks[static_cast<std::size_t>(j - n_dq)].row;
    } else {
      // H is read in its lower triangle, as the factorisations read it (the Problem contract
      // makes it symmetric): j is separable in H when row j left of the diagonal and column j
      // below it are zero. Of row j only the dense columns need testing (a separable column i
      // < j had its entry (j, i) tested with it), and a dense j usually fails at the first.
      const double* hrow = H.data() + j;  // row j: entry (j, c) at hrow[c * n_]
      separable = opt_.exploit_structure && hjj > 0.0 &&
                  (nd_ == 0 || hrow[static_cast<Eigen::Index>(dense_idx_[0]) * n_] == 0.0);
      if (separable) {
        std::uint64_t bits = 0;
        for (int i = 1; i < nd_; ++i)
          bits |= std::bit_cast<std::uint64_t>(hrow[static_cast<Eigen::Index>(dense_idx_[i]) * n_]);
        separable = (bits << 1) == 0 &&
                    all_zero(H.data() + static_cast<Eigen::Index>(j) * n_ + j + 1, n_ - j - 1);
      }
      if (separable) {
        const double* ac = A.data() + static_cast<Eigen::Index>(j) * m_;
        int k = 0;  // the first non-zero, skipping zeros four at a time
        while (k + 4 <= m_ && all_zero(ac + k, 4)) k += 4;
        for (; k < m_; ++k) {
          if (ac[k] != 0.0) {
            row = k;
            break;
          }
        }
        separable = row < 0 || all_zero(ac + row + 1, m_ - row - 1);
      }
    }
    if (separable) {
      dense_pos_[j] = -1;
      sep_row_[j] = row;
      sep_h_[j] = hjj;
      sep_sqrt_[j] = std::sqrt(hjj);
      sep_list_[n_sep_++] = j;
      if (row >= 0) {
        sep_next_[j] = row_sep_first_[row];
        row_sep_first_[row] = j;
      }
    } else {
      dense_pos_[j] = nd_;
      dense_idx_[nd_++] = j;
      sep_row_[j] = -1;
    }
  }
  dense_prefix_ = nd_ == 0 || dense_idx_[nd_ - 1] == nd_ - 1;
  separable_suffix_ = dense_prefix_ && nd_ + n_sep_ == n_;

  // The dense block of A, unnormalised: A itself when the dense variables are its first
  // columns, else a gathered copy. Rows are normalised where read, times row_scale_ (dense_a()).
  if (dense_prefix_) {
    ad_ = A.data();
  } else {
    for (int i = 0; i < nd_; ++i) Ad_.col(i).head(m_) = A.col(dense_idx_[i]);
    ad_ = Ad_.data();
  }
  ad_stride_ = dense_prefix_ ? A.outerStride() : Ad_.outerStride();

  // Squared row norms over all columns, in lts_ until the pass over the rows below replaces
  // them with the thresholds.
  auto squared_norm = lts_.head(m_);
  row_squared_norms(ad_, ad_stride_, nd_, m_, squared_norm.data());
  for (int s = 0; s < n_sep_; ++s) {
    const int j = sep_list_[s];
    if (sep_row_[j] >= 0) squared_norm[sep_row_[j]] += A(sep_row_[j], j) * A(sep_row_[j], j);
  }
  // 1/sqrt over the whole vector with packed square roots and divisions (a select would
  // compile to one scalar sqrt and division per row); empty rows go back to 0 below.
  auto scale = row_scale_.head(m_);
  scale = squared_norm.array().max(std::numeric_limits<double>::min()).sqrt().inverse();
  for (int s = 0; s < n_sep_; ++s) {
    const int j = sep_list_[s];
    sep_coef_[j] = sep_row_[j] >= 0 ? A(sep_row_[j], j) * scale[sep_row_[j]] : 0.0;
  }

  // One pass over the rows: kind and the thresholds the scan tests, the normalised bounds
  // widened by tolerance * |bound| (infinite for equality and empty rows, which it never picks,
  // and for infinite sides). The arrays through local pointers: a char store may alias any
  // object, so the members' data pointers would be reloaded after every kind stored.
  const double tol = opt_.tolerance;
  const double *lba = p.lbA.data(), *uba = p.ubA.data();
  double *row_scale = scale.data(), *lts = lts_.data(), *uts = uts_.data();
  char* row_kind = row_kind_.data();
  int equalities = 0;
  for (int k = 0; k < m_; ++k) {
    const double lo = lba[k], hi = uba[k];
    if (lo >= kInfinity || hi <= -kInfinity) return false;
    if (lts[k] == 0.0) {  // the squared norm (still in lts_): 0 = a'x for every x
      row_scale[k] = 0.0;
      if ((is_lower_finite(lo) && lo > 0.0) || (is_upper_finite(hi) && hi < 0.0)) return false;
      row_kind[k] = kSkip;
      lts[k] = -kInf;
      uts[k] = kInf;
      continue;
    }
    const bool lower = is_lower_finite(lo), upper = is_upper_finite(hi);
    const bool equality = lower && lo == hi;
    row_kind[k] = equality ? kEquality : kNormal;
    equalities += equality ? 1 : 0;
    const double lbn = lo * row_scale[k], ubn = hi * row_scale[k];
    lts[k] = lower && !equality ? lbn - tol * std::abs(lbn) : -kInf;
    uts[k] = upper && !equality ? ubn + tol * std::abs(ubn) : kInf;
  }
  equality_rows_ = equalities;
  const double *lb = p.lb.data(), *ub = p.ub.data();
  double *lbt = lbt_.data(), *ubt = ubt_.data();
  char* bound_kind = bound_kind_.data();
  for (int j = 0; j < n_; ++j) {
    const double lo = lb[j], hi = ub[j];
    if (lo >= kInfinity || hi <= -kInfinity) return false;
    const bool fixed = is_lower_finite(lo) && lo == hi;
    bound_kind[j] = fixed ? kEquality : kNormal;
    equalities += fixed ? 1 : 0;
    lbt[j] = !fixed && is_lower_finite(lo) ? lo - tol * std::abs(lo) : -kInf;
    ubt[j] = !fixed && is_upper_finite(hi) ? hi + tol * std::abs(hi) : kInf;
  }
  equality_count_ = equalities;
  return true;
}

double DualActiveSet::load_dense_block(const Problem& p) noexcept {
  if (dense_prefix_) {
    const double hmax =
        with_dense_size(nd_, [&](auto N) { return copy_lower<N()>(p.H, h_shift_, nd_, L_); });
    return eq_rho_ > 0.0 ? add_equality_penalty() : hmax;
  }
  auto Ld = L_.topLeftCorner(nd_, nd_);
  for (int c = 0; c < nd_; ++c)
    for (int r = c; r < nd_; ++r) Ld(r, c) = p.H(dense_idx_[r], dense_idx_[c]);
  if (h_shift_ != 0.0) Ld.diagonal().array() += h_shift_;
  return eq_rho_ > 0.0 ? add_equality_penalty() : Ld.diagonal().cwiseAbs().maxCoeff();
}

bool DualActiveSet::prepare_equality_penalty(const Problem& p) noexcept {
  double hmax = 0.0;
  for (int i = 0; i < nd_; ++i) hmax = std::max(hmax, std::abs(p.H(dense_idx_[i], dense_idx_[i])));
  const double rho = hmax > 0.0 ? hmax : 1.0;
  eq_g_ = p.g;
  int count = 0;
  for (int k = 0; k < m_; ++k) {
    if (!penalised_row(k)) continue;
    ++count;
    // rho b a with the normalised row a = A_k row_scale_[k] and bound b = lbA_k row_scale_[k].
    const double w = rho * (p.lbA[k] * row_scale_[k]) * row_scale_[k];
    if (w == 0.0) continue;
    for (int i = 0; i < nd_; ++i) eq_g_[dense_idx_[i]] -= w * dense_a(k, i);
  }
  for (int i = 0; i < nd_; ++i) {
    const int j = dense_idx_[i];
    if (bound_kind_[j] != kEquality) continue;
    ++count;
    eq_g_[j] -= rho * p.lb[j];
  }
  eq_rho_ = count > 0 ? rho : 0.0;
  return count > 0;
}

double DualActiveSet::add_equality_penalty() noexcept {
  auto Ld = L_.topLeftCorner(nd_, nd_);
  for (int k = 0; k < m_; ++k) {
    if (!penalised_row(k)) continue;
    const double s = row_scale_[k];
    for (int i = 0; i < nd_; ++i) ak_[i] = dense_a(k, i) * s;
    for (int c = 0; c < nd_; ++c) {
      const double w = eq_rho_ * ak_[c];
      if (w == 0.0) continue;
      for (int r = c; r < nd_; ++r) Ld(r, c) += w * ak_[r];
    }
  }
  for (int i = 0; i < nd_; ++i)
    if (bound_kind_[dense_idx_[i]] == kEquality) Ld(i, i) += eq_rho_;
  return Ld.diagonal().cwiseAbs().maxCoeff();
}

DualActiveSet::Factor DualActiveSet::factorise(const Problem& p) noexcept {
  jscale_ = 0.0;
  jscale_squared_ = 0.0;
  if (nd_ == 0) return Factor::ok;
  auto Ld = L_.topLeftCorner(nd_, nd_);
  const double hmax = load_dense_block(p);
  failed_pivot_ = -1;
  if (nd_ <= kSmallCholesky) {
    failed_pivot_ = with_dense_size(
        nd_, [&](auto N) { return small_cholesky<N()>(Ld, inv_diag_.data(), failed_value_); });
    if (failed_pivot_ >= 0) return Factor::not_positive;
  } else {
    Eigen::Ref<MatrixX> Lr(Ld);
    Eigen::LLT<Eigen::Ref<MatrixX>> llt(Lr);
    if (llt.info() != Eigen::Success) {
      // Failure path only: the left-looking factorisation of a fresh copy finds which pivot.
      load_dense_block(p);
      failed_pivot_ = small_cholesky<0>(Ld, inv_diag_.data(), failed_value_);
      return Factor::not_positive;
    }
    inv_diag_.head(nd_) = Ld.diagonal().cwiseInverse();
  }
  // Strict convexity, relative to the scale of H: the smallest pivot must not be rounding noise.
  const double pmin = Ld.diagonal().minCoeff();
  if (!(pmin * pmin > 1e2 * kEps * hmax)) return Factor::rounding;
  jscale_ = inv_diag_.head(nd_).maxCoeff();
  jscale_squared_ = jscale_ > 1e-100 && jscale_ < 1e100 ? jscale_ * jscale_ : -1.0;
  implicit_ = nd_ > opt_.explicit_inverse_max;
  explicit_at_ = opt_.explicit_after < 0.0
                     ? std::numeric_limits<int>::max()
                     : std::max(16, static_cast<int>(opt_.explicit_after * nd_));
  inverse_ready_ = false;  // formed by cold_start() only if the hot start does not settle it
  return Factor::ok;
}

void DualActiveSet::load_gradient(const VectorX& g) noexcept {
  for (int i = 0; i < nd_; ++i) gd_[i] = g[dense_idx_[i]];
}

void DualActiveSet::clear_working_set() noexcept {
  for (int i = 0; i < q_; ++i) is_active_[act_id_[i]] = 0;
  for (int w = nd_; w < neff_; ++w) wmap_[wvar_[w]] = -1;
  q_ = 0;
  neff_ = nd_;
}

void DualActiveSet::cold_start(const VectorX& g) noexcept {
  clear_working_set();
  x_peak_ = 0.0;
  if (nd_ > 0) {
    const auto L = L_.topLeftCorner(nd_, nd_).triangularView<Eigen::Lower>();
    if (implicit_) {
      // J = T Q with T = L^-T applied by triangular solves; of Q only the active columns Q1
      // are kept (none yet).
      d_.head(nd_) = gd_.head(nd_);
      L.solveInPlace(d_.head(nd_));
      xd_.head(nd_) = -d_.head(nd_);
      L.transpose().solveInPlace(xd_.head(nd_));
    } else {
      // J = L^-T, formed once per factorisation and kept in scratch_ in J's own layout (a
      // repeated cold start, or the next proximal iteration, copies it contiguously).
      if (!inverse_ready_) {
        if (nd_ <= kSmallInverse) {
          with_dense_size(nd_, [&](auto N) {
            inverse_transpose_lower<N()>(L_.topLeftCorner(nd_, nd_),
                                         scratch_.topLeftCorner(nd_, nd_), inv_diag_.data());
          });
        } else {
          invert_lower(L_.topLeftCorner(nd_, nd_), R_.topLeftCorner(nd_, nd_),
                       J_.topLeftCorner(nd_, nd_), inv_diag_.data());
          scratch_.topLeftCorner(nd_, nd_) = R_.topLeftCorner(nd_, nd_).transpose();
        }
        inverse_ready_ = true;
      }
      with_dense_size(nd_, [&](auto N) {
        start_from_inverse<N()>(scratch_, J_, gd_.data(), nd_, d_.data(), xd_.data());
      });
    }
  }
  for (int w = 0; w < nd_; ++w) wvar_[w] = dense_idx_[w];
  for (int s = 0; s < n_sep_; ++s) {
    const int j = sep_list_[s];
    x_[j] = -g[j] / sep_h_[j];
  }
}

double DualActiveSet::value(int id) const noexcept {
  if (sides_.is_row(id)) {
    const int k = ConstraintSides::row(id);
    double v = 0.0;
    for (int i = 0; i < nd_; ++i) v += dense_a(k, i) * xd_[i];
    v *= row_scale_[k];
    for (int j = row_sep_first_[k]; j >= 0; j = sep_next_[j]) v += sep_coef_[j] * x_[j];
    return ConstraintSides::upper(id) ? -v : v;
  }
  const int j = sides_.variable(id);
  const double v = dense_pos_[j] >= 0 ? xd_[dense_pos_[j]] : x_[j];
  return ConstraintSides::upper(id) ? -v : v;
}

double DualActiveSet::rhs(int id) const noexcept {
  if (sides_.is_row(id)) {
    // Normalised; an infinite side stays infinite.
    const int k = ConstraintSides::row(id);
    if (ConstraintSides::upper(id)) {
      const double hi = problem_->ubA[k];
      return is_upper_finite(hi) ? -hi * row_scale_[k] : -kInf;
    }
    const double lo = problem_->lbA[k];
    return is_lower_finite(lo) ? lo * row_scale_[k] : -kInf;
  }
  const int j = sides_.variable(id);
  return ConstraintSides::upper(id) ? -problem_->ub[j] : problem_->lb[j];
}

void DualActiveSet::activate(int j) noexcept {
  if (wmap_[j] >= 0) return;
  const int w = neff_++;
  wmap_[j] = w;
  wvar_[w] = j;
  if (implicit_) {  // no active normal involves j: its row of Q1 is zero
    J_.row(w).head(q_).setZero();
    return;
  }
  J_.row(w).head(neff_).setZero();
  J_.col(w).head(neff_).setZero();
  J_(w, w) = 1.0 / sep_sqrt_[j];
}

// |d2| > kDependence max(|d|, jscale_), from the squares d2sq = |d2|^2 and dsq = |d|^2: without
// square roots while jscale_ keeps the squares far from overflow and underflow (|d| <= sqrt(n)
// jscale_ for a unit normal), by them otherwise.
bool DualActiveSet::exceeds_dependence(double d2sq, double dsq) const noexcept {
  if (jscale_squared_ >= 0.0)
    return d2sq > kDependence * kDependence * std::max(dsq, jscale_squared_);
  return std::sqrt(d2sq) > kDependence * std::max(std::sqrt(dsq), jscale_);
}

// Q1 (the first q columns of J_ in the range-space form, orthonormal in working coordinates) is
// completed to an orthogonal Q = [Q1 Q2] by a Householder QR of Q1 (Q = H_0 ... H_q-1, whose
// first q columns are Q1 up to sign, so Q1 itself is kept), and J = T Q with T = Leff^-T:
// the explicit form's J for the same working set, R unchanged (Leff^-1 N = Q1 R either way).
// O(neff^2 q) for the QR and O(nd^2 neff / 2) for T. scratch_ is the workspace (the range-space
// form never formed L^-T there).
void DualActiveSet::form_explicit_j() noexcept {
  const int n = neff_;
  auto W = scratch_.topLeftCorner(n, n);
  W.leftCols(q_) = J_.topLeftCorner(n, q_);
  double* beta = reflected_.data();
  for (int k = 0; k < q_; ++k) {
    auto x = W.col(k).segment(k, n - k);
    const double norm = x.norm();
    const double alpha = x[0] >= 0.0 ? -norm : norm;
    x[0] -= alpha;  // v = x - alpha e1, stored in place of x
    const double vv = x.squaredNorm();
    beta[k] = vv > 0.0 ? 2.0 / vv : 0.0;
    for (int c = k + 1; c < q_; ++c) {
      auto y = W.col(c).segment(k, n - k);
      y -= (beta[k] * x.dot(y)) * x;
    }
  }
  // Q2 = the last n - q columns of H_0 ... H_q-1 I, accumulated from the last reflector.
  J_.block(0, q_, n, n - q_).setZero();
  for (int c = q_; c < n; ++c) J_(c, c) = 1.0;
  for (int k = q_ - 1; k >= 0; --k) {
    const auto x = W.col(k).segment(k, n - k);
    for (int c = q_; c < n; ++c) {
      auto y = J_.col(c).segment(k, n - k);
      y -= (beta[k] * x.dot(y)) * x;
    }
  }
  // J = T Q: the dense rows solve L' X = Q a column at a time (Eigen's matrix solve would
  // allocate its blocking workspace at these sizes), the separable ones are scaled.
  const auto Lt = L_.topLeftCorner(nd_, nd_).triangularView<Eigen::Lower>().transpose();
  for (int c = 0; c < n; ++c) Lt.solveInPlace(J_.col(c).head(nd_));
  for (int w = nd_; w < n; ++w) J_.row(w).head(n) /= sep_sqrt_[wvar_[w]];
  implicit_ = false;
}

void DualActiveSet::compute_directions(int id) noexcept {
  const bool upper = ConstraintSides::upper(id);
  if (implicit_) {
    // d = Q' T' n with T' n = [L^-1 n_D; n_s / sqrt(h_s)].
    if (sides_.is_row(id)) {
      const int k = ConstraintSides::row(id);
      for (int j = row_sep_first_[k]; j >= 0; j = sep_next_[j]) activate(j);
      ak_.head(neff_).setZero();
      for (int i = 0; i < nd_; ++i) ak_[i] = dense_a(k, i) * row_scale_[k];
      for (int j = row_sep_first_[k]; j >= 0; j = sep_next_[j])
        ak_[wmap_[j]] = sep_coef_[j] / sep_sqrt_[j];
    } else {
      const int j = sides_.variable(id);
      if (dense_pos_[j] >= 0) {
        ak_.head(neff_).setZero();
        ak_[dense_pos_[j]] = 1.0;
      } else {
        activate(j);
        ak_.head(neff_).setZero();
        ak_[wmap_[j]] = 1.0 / sep_sqrt_[j];
      }
    }
    if (nd_ > 0)
      L_.topLeftCorner(nd_, nd_).triangularView<Eigen::Lower>().solveInPlace(ak_.head(nd_));
    if (upper) ak_.head(neff_) = -ak_.head(neff_);
    range_space_directions();
  } else if (sides_.is_row(id)) {
    const int k = ConstraintSides::row(id);
    for (int j = row_sep_first_[k]; j >= 0; j = sep_next_[j]) activate(j);
    auto d = d_.head(neff_);
    if (nd_ > 0) {
      // Small products as inlined dot products: Eigen's out-of-line gemv costs more than
      // the arithmetic at these sizes.
      const double sk = row_scale_[k];
      for (int i = 0; i < nd_; ++i) ak_[i] = dense_a(k, i) * sk;
      if (nd_ <= kInlineDot) {
        with_dense_size(nd_, [&](auto N) {
          dense_dots<N()>(J_.data(), J_.outerStride(), ak_.data(), nd_, neff_, d.data());
        });
      } else {
        for (int c = 0; c < neff_; ++c) d[c] = J_.col(c).head(nd_).dot(ak_.head(nd_));
      }
    } else {
      d.setZero();
    }
    for (int j = row_sep_first_[k]; j >= 0; j = sep_next_[j])
      d += sep_coef_[j] * J_.row(wmap_[j]).head(neff_).transpose();
    if (upper) d = -d;
  } else {
    const int j = sides_.variable(id);
    int w = dense_pos_[j];
    if (w < 0) {
      activate(j);
      w = wmap_[j];
    }
    if (upper) {
      d_.head(neff_) = -J_.row(w).head(neff_).transpose();
    } else {
      d_.head(neff_) = J_.row(w).head(neff_).transpose();
    }
  }
  if (!implicit_) {
    const int nfree = neff_ - q_;
    double d1sq = 0.0, d2sq = 0.0;
    for (int c = 0; c < q_; ++c) d1sq += d_[c] * d_[c];
    for (int c = q_; c < neff_; ++c) d2sq += d_[c] * d_[c];
    // Rounding in d = J'n is relative to the size of J (up to 1/min L_ii: an ill-conditioned
    // H, e.g. a joint that moves no task and has only the regularisation), not to |d|: a d2 at
    // that noise level is no direction, and stepping along it produced a zero or negative z'n.
    dependent_ = !exceeds_dependence(d2sq, d1sq + d2sq);
    if (nfree > 0 && neff_ <= kInlineDot) {
      with_dense_size(neff_, [&](auto N) {
        combine_columns<N()>(J_.data(), J_.outerStride(), d_.data(), q_, neff_, z_.data());
      });
    } else if (nfree > 0) {
      auto z = z_.head(neff_);
      z = J_.col(q_).head(neff_) * d_[q_];
      for (int c = q_ + 1; c < neff_; ++c) z += J_.col(c).head(neff_) * d_[c];
    } else {
      z_.head(neff_).setZero();
    }
  }
  if (q_ > 0) {
    r_.head(q_) = d_.head(q_);
    solve_upper(R_, r_inv_diag_.data(), q_, r_.data());
  }
  ztn_ = normal_dot_z(id);
  // z'n = |d2|^2 > 0 in exact arithmetic; a non-positive value is rounding: no primal step.
  if (!dependent_ && !(ztn_ > 0.0)) dependent_ = true;
}

// Implicit J = T Q (T = Leff^-T) keeps only Q1, the active columns of Q, in J_: with
// v = T'n in ak_, d1 = Q1'v and the part of v outside the active normals' span,
// w = v - Q1 d1 (Gram-Schmidt, see below), is Q2 d2, so |d2| = |w| and
// z = T Q2 d2 = T w. Every operation is O(neff q) instead of the O(neff^2) of rotating the
// whole of Q, which for the 100-DoF chain with a handful of active rows was the largest cost
// after the factorisation. On return ak_ holds w (add_active() appends w / |w| to Q1).
void DualActiveSet::range_space_directions() noexcept {
  auto v = ak_.head(neff_);
  const double dn = v.norm();
  for (int c = 0; c < q_; ++c) d_[c] = 0.0;
  // Modified Gram-Schmidt against Q1, repeated only when the pass cancelled more than
  // 1 - 1/sqrt(2) of |v| (the Daniel-Gragg-Kaufman-Stewart criterion: a second pass then
  // restores orthogonality to rounding, "twice is enough"); without cancellation one pass
  // leaves w orthogonal to Q1 to rounding already.
  double before = dn;
  for (int pass = 0; pass < 2; ++pass) {
    for (int c = 0; c < q_; ++c) {
      const auto qc = J_.col(c).head(neff_);
      const double e = qc.dot(v);
      d_[c] += e;
      v -= e * qc;
    }
    const double after = v.norm();
    if (q_ == 0 || after > std::sqrt(0.5) * before) break;
    before = after;
  }
  d2norm_ = v.norm();
  dependent_ = !(d2norm_ > kDependence * std::max(dn, jscale_));
  z_.head(neff_) = v;
  if (nd_ > 0) {
    L_.topLeftCorner(nd_, nd_).triangularView<Eigen::Lower>().transpose().solveInPlace(
        z_.head(nd_));
  }
  for (int w = nd_; w < neff_; ++w) z_[w] /= sep_sqrt_[wvar_[w]];
}

double DualActiveSet::normal_dot_z(int id) const noexcept {
  double v;
  if (sides_.is_row(id)) {
    const int k = ConstraintSides::row(id);
    v = 0.0;
    for (int i = 0; i < nd_; ++i) v += dense_a(k, i) * z_[i];
    v *= row_scale_[k];
    for (int j = row_sep_first_[k]; j >= 0; j = sep_next_[j]) v += sep_coef_[j] * z_[wmap_[j]];
  } else {
    const int j = sides_.variable(id);
    v = z_[dense_pos_[j] >= 0 ? dense_pos_[j] : wmap_[j]];
  }
  return ConstraintSides::upper(id) ? -v : v;
}

void DualActiveSet::step_primal(double t) noexcept {
  if (nd_ > 0) xd_.head(nd_) += t * z_.head(nd_);
  for (int w = nd_; w < neff_; ++w) x_[wvar_[w]] += t * z_[w];
}

// (J_i, J_i+1) <- (c J_i + s J_i+1, c J_i+1 - s J_i) over the working rows, vectorised.
void DualActiveSet::rotate_columns(int i, double c, double s) noexcept {
  double* __restrict x = &J_(0, i);
  double* __restrict y = &J_(0, i + 1);
  for (int r = 0; r < neff_; ++r) {
    const double xr = x[r], yr = y[r];
    x[r] = c * xr + s * yr;
    y[r] = c * yr - s * xr;
  }
}

// The Householder reflection P = I - beta v v' on J's columns q..neff-1 that maps d2 = d(q:neff)
// to -sigma e1, sigma = sign(d_q) |d2| (v = d2 + sigma e1, so v_0 adds two numbers of one sign
// and v'v = 2 sigma v_0 has no cancellation): J2 <- J2 - beta (J2 v) v'. J2 v = z + sigma J_q,
// with z = J2 d2 as compute_directions() left it for this d: one square root and neff (neff - q)
// multiply-adds, where zeroing d2 by plane rotations costs neff - q - 1 square roots and
// divisions in a dependent chain and 4 neff multiplies per rotation. The rounding of z is
// relative to |J| |d2| <= |J| |v|, so it stays at that level in the update. R's diagonal takes
// either sign; nothing reads its sign.
void DualActiveSet::reflect_free_columns() noexcept {
  const int nfree = neff_ - q_;
  double* __restrict v = d_.data() + q_;
  double tail = 0.0;
  for (int c = 1; c < nfree; ++c) tail += v[c] * v[c];
  if (!(tail > 0.0)) return;  // d2 is d_q e1 already (or a single free column)
  const double norm = std::sqrt(v[0] * v[0] + tail);
  const double sigma = v[0] >= 0.0 ? norm : -norm;
  v[0] += sigma;
  const double beta = 1.0 / (sigma * v[0]);
  const Eigen::Index ld = J_.outerStride();
  double* J2 = J_.data() + q_ * ld;
  with_dense_size(neff_ <= kInlineDot ? neff_ : 0, [&](auto N) {
    reflect_columns<N()>(J2, ld, z_.data(), sigma, beta, v, neff_, nfree, reflected_.data());
  });
  v[0] = -sigma;
  for (int c = 1; c < nfree; ++c) v[c] = 0.0;
}

// Appends constraint `id` (whose d = J'n is in d_) to the active set: an orthogonal
// transformation P of J's columns q.. zeroes d below position q (P d becomes d's new value,
// and J P the new J), and d's head becomes R's new column.
void DualActiveSet::add_active(int id, double multiplier, bool equality) noexcept {
  if (implicit_) {  // range space: Q1 gains w / |w|, R the column [d1; |w|]
    J_.col(q_).head(neff_) = ak_.head(neff_) / d2norm_;
    d_[q_] = d2norm_;
  } else if (neff_ > kMaxRotatedSize) {
    reflect_free_columns();
  } else {
    for (int j = neff_ - 1; j > q_; --j) {  // plane rotations from the last column up
      const double b = d_[j];
      if (b == 0.0) continue;
      const double a = d_[j - 1];
      const double h = std::sqrt(a * a + b * b);
      const double c = a / h, s = b / h;
      d_[j - 1] = h;
      d_[j] = 0.0;
      rotate_columns(j - 1, c, s);
    }
  }
  R_.col(q_).head(q_ + 1) = d_.head(q_ + 1);
  r_inv_diag_[q_] = 1.0 / d_[q_];
  act_id_[q_] = id;
  act_eq_[q_] = equality ? 1 : 0;
  u_[q_] = multiplier;
  is_active_[id] = 1;
  ++q_;
}

// Removes the active constraint at `position`: R's columns shift left and the Hessenberg
// entries left behind are rotated away, with the same rotations applied to J's columns.
void DualActiveSet::drop_active(int position) noexcept {
  is_active_[act_id_[position]] = 0;
  for (int i = position; i + 1 < q_; ++i) {
    act_id_[i] = act_id_[i + 1];
    act_eq_[i] = act_eq_[i + 1];
    u_[i] = u_[i + 1];
    R_.col(i).head(i + 2) = R_.col(i + 1).head(i + 2);
  }
  --q_;
  for (int i = position; i < q_; ++i) {
    const double a = R_(i, i), b = R_(i + 1, i);
    if (b == 0.0) continue;
    const double h = std::sqrt(a * a + b * b);
    const double c = a / h, s = b / h;
    R_(i, i) = h;
    R_(i + 1, i) = 0.0;
    for (int col = i + 1; col < q_; ++col) {
      const double t0 = R_(i, col), t1 = R_(i + 1, col);
      R_(i, col) = c * t0 + s * t1;
      R_(i + 1, col) = c * t1 - s * t0;
    }
    rotate_columns(i, c, s);
  }
  // The columns from `position` on hold new diagonals (an entry above the old one, rotated).
  for (int i = position; i < q_; ++i) r_inv_diag_[i] = 1.0 / R_(i, i);
}

double DualActiveSet::x_norm() const noexcept {
  double s = nd_ > 0 ? xd_.head(nd_).squaredNorm() : 0.0;
  if (separable_suffix_) {
    if (n_sep_ > 0) s += x_.segment(nd_, n_sep_).squaredNorm();  // contiguous: vectorised
  } else {
    for (int i = 0; i < n_sep_; ++i) s += x_[sep_list_[i]] * x_[sep_list_[i]];
  }
  if (s <= std::numeric_limits<double>::max()) return std::sqrt(s);
  // Entries past 1e154 overflow their squares: an infinite |x| would make every violation
  // look like rounding (most_violated() scales its tolerance by it). Scale by the largest.
  double peak = nd_ > 0 ? xd_.head(nd_).lpNorm<Eigen::Infinity>() : 0.0;
  for (int i = 0; i < n_sep_; ++i) peak = std::max(peak, std::abs(x_[sep_list_[i]]));
  if (!(peak > 0.0) || !std::isfinite(peak)) return peak;
  double t = nd_ > 0 ? (xd_.head(nd_) / peak).squaredNorm() : 0.0;
  for (int i = 0; i < n_sep_; ++i) t += (x_[sep_list_[i]] / peak) * (x_[sep_list_[i]] / peak);
  return peak * std::sqrt(t);
}

// Adds `id` as an equality of the current working set whatever the sign of its multiplier:
// the new point minimises the objective on the enlarged set of equalities.
// A dependent equality is consistent if its residual is rounding: relative to the largest x
// of the solve so far, not only the current one. Steps that cancel (the unconstrained
// minimiser of size 0.05 projected onto a plane through 0) leave an x of 1e-17 whose
// rounding is of the same size, which the current |x| alone called an inconsistency.
DualActiveSet::Outcome DualActiveSet::force_add(int id, bool equality) noexcept {
  const double b = rhs(id);
  const double s = value(id) - b;
  x_peak_ = std::max(x_peak_, x_norm());
  compute_directions(id);
  if (dependent_) {
    if (!equality) return Outcome::ok;  // a warm-start constraint already implied: skip it
    return std::abs(s) <= opt_.tolerance * (std::abs(b) + x_peak_) ? Outcome::ok
                                                                   : Outcome::infeasible;
  }
  const double t = -s / ztn_;
  step_primal(t);
  if (q_ > 0) u_.head(q_) -= t * r_.head(q_);
  add_active(id, t, equality);
  ++iterations_;
  return Outcome::ok;
}

// The most violated constraint at the current point, in normalised units (-1: none). On the
// first pass of a solve the separable variables outside the working space are checked too:
// they sit at their own minimisers -g_j / h_j and never move while outside.
int DualActiveSet::most_violated(bool first_pass) noexcept {
  const double tol = opt_.tolerance;
  const Problem& p = *problem_;
  // Most violated constraint, in normalised units.
  if (nd_ > 0) {
    scaled_products(ad_, ad_stride_, xd_.data(), nd_, row_scale_.data(), m_, row_value_.data());
  } else {
    row_value_.head(m_).setZero();
  }
  for (int s = 0; s < n_sep_; ++s) {
    const int j = sep_list_[s];
    if (sep_row_[j] >= 0) row_value_[sep_row_[j]] += sep_coef_[j] * x_[j];
  }
  // Score = violation - tolerance * (|b| + ||x||) - kDependence x_peak_; the largest positive
  // score enters. The last term is the rounding floor: x is reached from points of size
  // x_peak_ (the unconstrained minimiser, at the least), so its constraint values carry
  // rounding of eps x_peak_ whatever |x| is now. Without it a point near 0 on a row through 0
  // (b = 0) saw the rounding of a duplicated row as a violation, and the two copies swapped in
  // and out of the active set until max_iterations (the regression input
  // warm_max_iterations_on_a_duplicated_row).
  // Rows are scored as whole vectors (skipped and equality rows have infinite scan bounds);
  // an active row can only come out on top through rounding beyond the tolerance, and then
  // the rows are scanned again one by one, excluding active ones.
  const double xn = x_norm();
  x_peak_ = std::max(x_peak_, xn);
  const double txn = tol * xn + kDependence * x_peak_;
  int best_id = -1;
  double best = 0.0;
  if (m_ > 0) {
    const double* rv = row_value_.data();
    const double *lts = lts_.data(), *uts = uts_.data();
    // The two sides' maxima over packed pairs of rows; the row that enters, the first whose
    // value equals its side's maximum (the first maximum wins ties), is looked up only when
    // one does.
    Lanes2 mlo2 = {-kInf, -kInf}, mhi2 = mlo2;
    int r = 0;
    for (; r + 2 <= m_; r += 2) {
      const Lanes2 v = load2(rv + r);
      const Lanes2 slo = load2(lts + r) - v;
      const Lanes2 shi = v - load2(uts + r);
      mlo2 = slo > mlo2 ? slo : mlo2;
      mhi2 = shi > mhi2 ? shi : mhi2;
    }
    double mlo = std::max(mlo2[0], mlo2[1]), mhi = std::max(mhi2[0], mhi2[1]);
    if (r < m_) {
      mlo = std::max(mlo, lts[r] - rv[r]);
      mhi = std::max(mhi, rv[r] - uts[r]);
    }
    const double lo_score = mlo - txn, hi_score = mhi - txn;
    const double score = std::max(lo_score, hi_score);
    if (score > 0.0) {
      const bool upper = !(lo_score >= hi_score);
      const double target = upper ? mhi : mlo;
      int entering = 0;
      for (int k = 0; k < m_; ++k) {
        const double v = upper ? rv[k] - uts[k] : lts[k] - rv[k];
        if (v == target) {
          entering = k;
          break;
        }
      }
      const int id = ConstraintSides::row_side(entering, upper);
      if (!is_active_[id]) {
        best = score;
        best_id = id;
      } else {
        for (int k = 0; k < m_; ++k) {
          const double slo = (lts[k] - rv[k]) - txn;
          const double shi = (rv[k] - uts[k]) - txn;
          if (slo > best && !is_active_[ConstraintSides::row_side(k, false)]) {
            best = slo;
            best_id = ConstraintSides::row_side(k, false);
          }
          if (shi > best && !is_active_[ConstraintSides::row_side(k, true)]) {
            best = shi;
            best_id = ConstraintSides::row_side(k, true);
          }
        }
      }
    }
  }
  // Bounds of dense and working variables; a separable variable outside the working space
  // sits at its own minimiser -g_j / h_j and never moves, so it is checked on the first pass.
  auto check_bound = [&](int j, double v) {
    const int lower_id = sides_.bound_side(j, false), upper_id = sides_.bound_side(j, true);
    const double slo = (lbt_[j] - v) - txn;
    const double shi = (v - ubt_[j]) - txn;
    if (slo > best && !is_active_[lower_id]) {
      best = slo;
      best_id = lower_id;
    } else if (shi > best && !is_active_[upper_id]) {
      best = shi;
      best_id = upper_id;
    }
  };
  for (int i = 0; i < nd_; ++i) check_bound(dense_idx_[i], xd_[i]);
  if (first_pass) {
    n_pending_ = 0;
    for (int i = 0; i < n_sep_; ++i) {
      const int j = sep_list_[i];
      if (wmap_[j] < 0 && (x_[j] < p.lb[j] || x_[j] > p.ub[j])) pending_[n_pending_++] = j;
      check_bound(j, x_[j]);
    }
  } else {
    for (int w = nd_; w < neff_; ++w) check_bound(wvar_[w], x_[wvar_[w]]);
    for (int i = 0; i < n_pending_; ++i)
      if (wmap_[pending_[i]] < 0) check_bound(pending_[i], x_[pending_[i]]);
  }
  return best_id;
}

// The Goldfarb-Idnani iteration from a dual-feasible working set.
DualActiveSet::Outcome DualActiveSet::iterate() noexcept {
  bool first_pass = true;
  for (;;) {
    if (implicit_ && iterations_ >= explicit_at_) form_explicit_j();
    const int best_id = most_violated(first_pass);
    first_pass = false;
    if (best_id < 0) return Outcome::ok;

    const int id = best_id;
    const double b = rhs(id);
    double s = value(id) - b;
    double u_new = 0.0;
    for (;;) {
      if (iterations_ >= max_iter_) return Outcome::max_iterations;
      compute_directions(id);
      // Dual step limit: the first active inequality whose multiplier reaches zero.
      double t1 = kInf;
      int leave = -1;
      for (int i = 0; i < q_; ++i) {
        if (act_eq_[i] || !(r_[i] > 0.0)) continue;
        const double ratio = u_[i] / r_[i];
        if (ratio < t1) {
          t1 = ratio;
          leave = i;
        }
      }
      const double t2 = dependent_ ? kInf : -s / ztn_;
      if (t1 == kInf && t2 == kInf) return Outcome::infeasible;
      ++iterations_;
      if (dependent_) {  // no primal direction: move the multipliers only
        u_.head(q_) -= t1 * r_.head(q_);
        u_new += t1;
        drop_active(leave);
        continue;
      }
      const double t = std::min(t1, t2);
      if (!std::isfinite(t) || !std::isfinite(ztn_)) return Outcome::numerical_error;
      step_primal(t);
      if (q_ > 0) u_.head(q_) -= t * r_.head(q_);
      u_new += t;
      if (t2 <= t1) {
        add_active(id, u_new, false);
        break;
      }
      drop_active(leave);
      s = value(id) - b;
    }
  }
}

// v = Leff^-1 n for constraint `id`, in working coordinates: Leff = diag(L, sqrt(h_j)) is the
// Cholesky factor of H restricted to the working space. The constraint's separable variables
// must be in the working space already. Returns false for a zero normal.
bool DualActiveSet::working_normal(int id, Eigen::Ref<VectorX> v) noexcept {
  v.head(neff_).setZero();
  if (sides_.is_row(id)) {
    const int k = ConstraintSides::row(id);
    for (int i = 0; i < nd_; ++i) v[i] = dense_a(k, i) * row_scale_[k];
    for (int j = row_sep_first_[k]; j >= 0; j = sep_next_[j])
      v[wmap_[j]] = sep_coef_[j] / sep_sqrt_[j];
  } else {
    const int j = sides_.variable(id);
    if (dense_pos_[j] >= 0) {
      v[dense_pos_[j]] = 1.0;
    } else {
      v[wmap_[j]] = 1.0 / sep_sqrt_[j];
    }
  }
  // Forward substitution with L (column-oriented: L is column-major), inlined at these sizes.
  for (int c = 0; c < nd_; ++c) {
    const double vc = v[c] *= inv_diag_[c];
    if (vc != 0.0)
      for (int r = c + 1; r < nd_; ++r) v[r] -= L_(r, c) * vc;
  }
  // The separable coordinates were scaled by 1 / sqrt(h_j) above: only the constraint's own
  // are non-zero.
  if (ConstraintSides::upper(id)) v.head(neff_) = -v.head(neff_);
  return v.head(neff_).squaredNorm() > 0.0;
}

// A constraint of the last optimal active set may re-enter this solve's working set only if
// it is still an inequality with a finite side (equalities are added anyway, skipped rows
// and infinite sides never).
bool DualActiveSet::warm_admissible(int id) const noexcept {
  if (sides_.is_row(id)) {
    const int k = ConstraintSides::row(id);
    return row_kind_[k] == kNormal &&
           (ConstraintSides::upper(id) ? is_upper_finite(problem_->ubA[k])
                                       : is_lower_finite(problem_->lbA[k]));
  }
  const int j = sides_.variable(id);
  return bound_kind_[j] == kNormal &&
         (ConstraintSides::upper(id) ? is_upper_finite(problem_->ub[j])
                                     : is_lower_finite(problem_->lb[j]));
}

// Hot start: takes the previous optimal active set W (and every equality) as it stands and
// solves the equality-constrained problem
//     min 0.5 x'Hx + g'x  s.t.  n_i'x = b_i (i in W)
// through the Cholesky factor: with V = Leff^-1 N and y = Leff^-1 g, the multipliers solve
// (V'V) u = b + V'y and x = Leff^-T (V u - y). If every inequality multiplier is non-negative
// and no constraint is violated, x satisfies the KKT conditions of the whole problem, so it is
// the optimum (strict convexity makes it unique): no working-set update, no J = L^-T, no
// rotations. Otherwise (the active set changed, or W is linearly dependent) the state is left
// for cold_start() and false returned.
bool DualActiveSet::hot_start(const VectorX& g, bool with_warm_set) noexcept {
  return hot_start_build(with_warm_set) && hot_start_solve(g);
}

// The working set, V and the Cholesky factor of G = V'V of the hot start. They depend on the
// factorisation and the constraints only, not on g: the proximal path re-solves with them.
bool DualActiveSet::hot_start_build(bool with_warm_set) noexcept {
  clear_working_set();
  for (int w = 0; w < nd_; ++w) wvar_[w] = dense_idx_[w];
  // The working set: equalities first (as the cold path adds them), then W, deduplicated and
  // filtered like the warm path; the separable variables they involve join the working space.
  // More constraints than the working space can hold make a dependent set: refuse the hot
  // start rather than leave one out (an equality left out was simply not enforced).
  auto admit = [&](int id, bool equality) {
    if (is_active_[id]) return true;
    if (q_ >= n_) return false;
    if (sides_.is_row(id)) {
      for (int j = row_sep_first_[ConstraintSides::row(id)]; j >= 0; j = sep_next_[j]) {
        if (wmap_[j] < 0) {
          wmap_[j] = neff_;
          wvar_[neff_++] = j;
        }
      }
    } else {
      const int j = sides_.variable(id);
      if (dense_pos_[j] < 0 && wmap_[j] < 0) {
        wmap_[j] = neff_;
        wvar_[neff_++] = j;
      }
    }
    act_id_[q_] = id;
    act_eq_[q_] = equality ? 1 : 0;
    is_active_[id] = 1;
    ++q_;
    return true;
  };
  for (int k = 0; k < m_; ++k)
    if (row_kind_[k] == kEquality && !admit(ConstraintSides::row_side(k, false), true))
      return false;
  for (int j = 0; j < n_; ++j)
    if (bound_kind_[j] == kEquality && !admit(sides_.bound_side(j, false), true)) return false;
  for (int w = 0; with_warm_set && w < warm_count_; ++w) {
    if (warm_admissible(warm_ids_[w]) && !admit(warm_ids_[w], false)) return false;
  }
  if (q_ > neff_) return false;  // more constraints than coordinates: dependent

  // V (in J_'s first q columns), the Gram matrix G = V'V (in R_, lower triangle) and its
  // Cholesky factor in place, with the dependence test of compute_directions(): a normal whose
  // component outside the span of the previous ones is below kDependence of its length or of
  // jscale_ (the rounding level of J'n: without that term a nearly free joint let through
  // sets the cold path would call dependent). A pivot of G is that component squared, found
  // by cancellation: its rounding is eps G_cc, so a duplicated row leaves a pivot of 1e-16
  // G_cc, far above kDependence^2 G_cc. The test is therefore on the pivot relative to its
  // rounding (components below ~5e-7 of the length go to the cold path, which is exact).
  auto G = R_.topLeftCorner(q_, q_);
  for (int i = 0; i < q_; ++i) {
    auto vi = J_.col(i).head(neff_);
    if (!working_normal(act_id_[i], J_.col(i))) return false;
    for (int k = 0; k <= i; ++k) G(i, k) = J_.col(k).head(neff_).dot(vi);
  }
  for (int c = 0; c < q_; ++c) {
    double pivot = G(c, c);
    for (int k = 0; k < c; ++k) pivot -= G(c, k) * G(c, k);
    if (!(pivot > std::max(kDependence * G(c, c), kDependence * kDependence * jscale_ * jscale_)))
      return false;
    const double lcc = std::sqrt(pivot);
    G(c, c) = lcc;
    for (int r = c + 1; r < q_; ++r) {
      double v = G(r, c);
      for (int k = 0; k < c; ++k) v -= G(r, k) * G(c, k);
      G(r, c) = v / lcc;
    }
  }

  return true;
}

// Multipliers and point of the hot start from hot_start_build()'s V and G, for the current g.
bool DualActiveSet::hot_start_solve(const VectorX& g) noexcept {
  auto G = R_.topLeftCorner(q_, q_);
  // y = Leff^-1 g over the working coordinates (in z_), then u = G^-1 (b + V'y).
  auto y = z_.head(neff_);
  for (int i = 0; i < nd_; ++i) y[i] = gd_[i];
  for (int w = nd_; w < neff_; ++w) y[w] = g[wvar_[w]];
  for (int c = 0; c < nd_; ++c) {
    const double yc = y[c] *= inv_diag_[c];
    if (yc != 0.0)
      for (int r = c + 1; r < nd_; ++r) y[r] -= L_(r, c) * yc;
  }
  for (int w = nd_; w < neff_; ++w) y[w] /= sep_sqrt_[wvar_[w]];
  auto u = u_.head(q_);
  for (int i = 0; i < q_; ++i) u[i] = rhs(act_id_[i]) + J_.col(i).head(neff_).dot(y);
  for (int c = 0; c < q_; ++c) {  // G = C C': forward, then backward substitution
    u[c] /= G(c, c);
    for (int r = c + 1; r < q_; ++r) u[r] -= G(r, c) * u[c];
  }
  for (int c = q_ - 1; c >= 0; --c) {
    for (int r = c + 1; r < q_; ++r) u[c] -= G(r, c) * u[r];
    u[c] /= G(c, c);
  }
  // Dual feasibility, with the warm path's allowance for rounding at degenerate vertices.
  const double umax = q_ > 0 ? u.cwiseAbs().maxCoeff() : 0.0;
  for (int i = 0; i < q_; ++i) {
    if (act_eq_[i] || u[i] >= 0.0) continue;
    if (u[i] < -1e3 * kEps * umax) return false;
    u[i] = 0.0;
  }

  // x = Leff^-T (V u - y): the working coordinates; the separable variables outside the
  // working space sit at their own minimisers.
  auto w = d_.head(neff_);
  w = -y;
  for (int i = 0; i < q_; ++i) w += u[i] * J_.col(i).head(neff_);
  for (int r = nd_ - 1; r >= 0; --r) {
    double v = w[r];
    for (int k = r + 1; k < nd_; ++k) v -= L_(k, r) * w[k];
    w[r] = v * inv_diag_[r];
  }
  if (nd_ > 0) xd_.head(nd_) = w.head(nd_);
  for (int s = 0; s < n_sep_; ++s) {
    const int j = sep_list_[s];
    x_[j] = -g[j] / sep_h_[j];
  }
  for (int i = nd_; i < neff_; ++i) x_[wvar_[i]] = w[i] / sep_sqrt_[wvar_[i]];
  // The hot start's point is held to the tolerance on its own size, with no rounding floor: a
  // bound on its rounding (|y| max 1 / Leff(i, i)) is loose for a nearly singular H and would
  // let a wrong active set through. A set it refuses goes to the warm path, whose x_peak_ is
  // measured along the way.
  x_peak_ = 0.0;

  // Iterative refinement on the working set: u came from the normal equations G u = b + V'y,
  // whose rounding grows with cond(G) = cond(V)^2 (1e6 and more with the proximal H + eps I
  // and rows of very different size), and equalities are not re-scanned below. Each step
  // solves G du = -(N'x - b) and moves x by Leff^-T V du, which changes N'x by exactly G du.
  // Residuals are relative to |b| + |x| (normalised units), as the cold path's tolerance.
  const double tol = opt_.tolerance;
  auto res = r_.head(q_);
  for (int step = 0;; ++step) {
    const double xn = x_norm();
    double worst = 0.0;
    for (int i = 0; i < q_; ++i) {
      const double b = rhs(act_id_[i]);
      res[i] = b - value(act_id_[i]);
      worst = std::max(worst, std::abs(res[i]) / (std::abs(b) + xn + 1e-300));
    }
    if (worst <= 1e-2 * tol) break;
    if (step == 2) {
      if (worst > tol) return false;  // the cold path's orthogonal updates are accurate
      break;
    }
    for (int c = 0; c < q_; ++c) {
      res[c] /= G(c, c);
      for (int r = c + 1; r < q_; ++r) res[r] -= G(r, c) * res[c];
    }
    for (int c = q_ - 1; c >= 0; --c) {
      for (int r = c + 1; r < q_; ++r) res[c] -= G(r, c) * res[r];
      res[c] /= G(c, c);
    }
    u += res;
    w.setZero();
    for (int i = 0; i < q_; ++i) w += res[i] * J_.col(i).head(neff_);
    for (int r = nd_ - 1; r >= 0; --r) {
      double v = w[r];
      for (int k = r + 1; k < nd_; ++k) v -= L_(k, r) * w[k];
      w[r] = v * inv_diag_[r];
    }
    if (nd_ > 0) xd_.head(nd_) += w.head(nd_);
    for (int i = nd_; i < neff_; ++i) x_[wvar_[i]] += w[i] / sep_sqrt_[wvar_[i]];
  }

  // Primal feasibility: the cold path's own test, so the two paths accept the same points.
  return most_violated(true) < 0;
}

void DualActiveSet::scatter_x(Eigen::Ref<VectorX> x) const noexcept {
  for (int i = 0; i < nd_; ++i) x[dense_idx_[i]] = xd_[i];
  for (int s = 0; s < n_sep_; ++s) x[sep_list_[s]] = x_[sep_list_[s]];
}

// ||Hx + g - sum_i u_i n_i||_inf in the problem's own units.
double DualActiveSet::stationarity(const Problem& p, const Eigen::Ref<const VectorX>& x) noexcept {
  auto grad = grad_.head(n_);
  if (dense_prefix_ && prox_eps_ == 0.0) {
    multiply_leading(p.H, nd_, x, grad);
    for (int s = 0; s < n_sep_; ++s) grad[sep_list_[s]] = sep_h_[sep_list_[s]] * x[sep_list_[s]];
  } else {
    multiply_leading(p.H, n_, x, grad);
  }
  grad += p.g;
  for (int i = 0; i < q_; ++i) {
    const int id = act_id_[i];
    const double sign = ConstraintSides::sign(id);
    if (sides_.is_row(id)) {
      const int k = ConstraintSides::row(id);
      grad -= (sign * u_[i] * row_scale_[k]) * p.A.row(k).transpose();
    } else {
      grad[sides_.variable(id)] -= sign * u_[i];
    }
  }
  return grad.lpNorm<Eigen::Infinity>();
}

// The strictly convex solve from the current factorisation: the hot start, then the warm
// start, then the cold start, with a proof of infeasibility from a warm start re-checked cold.
// `warm` allows the previous active set (warm_ids_) to be used.
DualActiveSet::Outcome DualActiveSet::add_equalities() noexcept {
  for (int k = 0; k < m_; ++k) {
    if (row_kind_[k] != kEquality) continue;
    const Outcome o = force_add(ConstraintSides::row_side(k, false), true);
    if (o != Outcome::ok) return o;
  }
  for (int j = 0; j < n_; ++j) {
    if (bound_kind_[j] != kEquality) continue;
    const Outcome o = force_add(sides_.bound_side(j, false), true);
    if (o != Outcome::ok) return o;
  }
  return Outcome::ok;
}

bool DualActiveSet::add_warm_set() noexcept {
  const int q_eq = q_;
  for (int w = 0; w < warm_count_; ++w) {
    const int id = warm_ids_[w];
    if (!is_active_[id] && warm_admissible(id)) force_add(id, false);
  }
  return restore_dual_feasibility(q_eq);
}

// A working set starts iterate() only if every inequality multiplier is non-negative; those
// negative at the rounding level are zero. The others are dropped one at a time, the most
// negative first, each with Goldfarb-Idnani's full step for a removal: with z and r the
// directions of the dropped normal n_p against the remaining set, x + (-u_p) z minimises on
// that set (its normals stay satisfied, N'z = 0) with multipliers u + u_p r. The set shrinks
// every time, so this ends dual feasible with the rest of the set kept. Positions below
// `q_eq` are equalities. False if a drop meets rounding trouble or max_iterations.
bool DualActiveSet::restore_dual_feasibility(int q_eq) noexcept {
  for (;;) {
    double umax = 0.0;
    for (int i = q_eq; i < q_; ++i) umax = std::max(umax, std::abs(u_[i]));
    int worst = -1;
    for (int i = 0; i < q_; ++i) {
      if (act_eq_[i] || !(u_[i] < -1e3 * kEps * umax)) continue;
      if (worst < 0 || u_[i] < u_[worst]) worst = i;
    }
    if (worst < 0) break;
    if (iterations_ >= max_iter_) return false;
    const int id = act_id_[worst];
    const double t = -u_[worst];
    drop_active(worst);
    compute_directions(id);
    if (dependent_ || !(ztn_ > 0.0) || !std::isfinite(t)) return false;  // the cold path
    step_primal(t);
    if (q_ > 0) u_.head(q_) -= t * r_.head(q_);
    x_peak_ = std::max(x_peak_, x_norm());
    ++iterations_;
  }
  for (int i = q_eq; i < q_; ++i)
    if (!act_eq_[i] && u_[i] < 0.0) u_[i] = 0.0;
  return true;
}

DualActiveSet::Outcome DualActiveSet::active_set(const VectorX& g, bool warm) noexcept {
  hot_used_ = false;
  warm_used_ = false;
  // The hot start from the previous optimal active set or, cold, from two or more equalities
  // alone: their minimiser is the optimum when it satisfies every inequality, and the hot start
  // finds it without forming J = L^-T or adding them one by one (a single equality costs less
  // as one Goldfarb-Idnani addition than the hot start's set-up and refinement check).
  const bool with_warm_set = warm && warm_count_ > 0;
  if (with_warm_set || equality_count_ >= 2) {
    // V and chol(G) of the previous hot start stay valid while the factorisation and the
    // working set are unchanged (the proximal path changes g only).
    const bool settled = hot_valid_ ? hot_start_solve(g) : hot_start(g, with_warm_set);
    if (settled) {
      hot_used_ = hot_valid_ = true;
      warm_used_ = with_warm_set;
      if (!with_warm_set) warm_count_ = 0;  // no inequality is active
      return Outcome::ok;                   // the active set (warm_ids_) is unchanged
    }
  }
  hot_valid_ = false;
  cold_start(g);

  Outcome outcome = add_equalities();
  if (outcome == Outcome::ok && warm && warm_count_ > 0) {
    if (add_warm_set()) {
      warm_used_ = true;
    } else {
      cold_start(g);
      outcome = add_equalities();
    }
  }
  if (outcome == Outcome::ok) outcome = iterate();
  if (outcome == Outcome::infeasible && warm_used_) {
    // A proof of infeasibility from a warm start is checked from a cold one: at a degenerate
    // vertex (more active constraints than variables, a feasible set of one point) the warm
    // working set can reach "infeasible" where the cold path finds the point (the regression
    // input warm_infeasible_at_a_one_point_feasible_set). Failure path only.
    warm_used_ = false;
    cold_start(g);
    outcome = add_equalities();
    if (outcome == Outcome::ok) outcome = iterate();
  }
  return outcome;
}

// The inequalities of the optimal active set become the next solve's warm start.
void DualActiveSet::keep_active_set() noexcept {
  warm_count_ = 0;
  for (int i = 0; i < q_; ++i)
    if (!act_eq_[i]) warm_ids_[warm_count_++] = act_id_[i];
}

namespace {

constexpr const char* kReasonEmptyRow =
    "a constraint can never hold: a row of zeros with a non-zero bound, or a lower bound of "
    "+inf or an upper bound of -inf";
constexpr const char* kReasonInfeasible =
    "the constraints admit no x: a violated constraint is a non-negative combination of "
    "active ones with the opposite sign";
constexpr const char* kReasonIterations = "max_iterations active-set changes were reached";
constexpr const char* kReasonProximal =
    "max_proximal_iterations proximal-point iterations were reached before x stopped moving "
    "(H is semidefinite with curvature near the proximal weight)";
constexpr const char* kReasonStep =
    "a step length or a curvature z'n was not finite (the data spans more than double "
    "precision)";
constexpr const char* kReasonNonFinite = "the solution has a non-finite entry";
constexpr const char* kReasonUnbounded =
    "the objective is unbounded below: a direction d with H d = 0 (to 1e-10 of max H_ii) and "
    "g'd < 0 that no constraint blocks";

}  // namespace

// A line step along the proximal step d from x = xnext_, where the objective falls
// ((H x + g)'d < -kRecession |g| |d|): with zero curvature (|H d|_inf <= kZeroCurvature
// max H_ii |d|_inf, the rounding level of the data) the objective is linear along d and the
// step goes to the first constraint side that turns against d (n'd < -kRecession |d|_2, unit
// n; sides nearly parallel to d do not block); with curvature and a slowly converging
// iteration (`slow`), to the minimiser along d, -slope / d'Hd, or that side if nearer. Returns
// the multiple t of d, +inf for a zero-curvature d that nothing blocks (with a feasible x: a
// certificate that the problem is unbounded), or -1 for no step.
double DualActiveSet::line_step(const Problem& p, const Eigen::Ref<const VectorX>& d,
                                const Eigen::Ref<const VectorX>& hd, double hmax,
                                bool slow) const noexcept {
  const double dinf = d.lpNorm<Eigen::Infinity>();
  if (!(dinf > 0.0)) return -1.0;
  const double d2 = d.norm();
  const double slope = p.g.dot(d) + xnext_.dot(hd);
  if (!(slope < -kRecession * p.g.norm() * d2)) return -1.0;
  const bool flat = hd.lpNorm<Eigen::Infinity>() <= kZeroCurvature * hmax * dinf;
  double t = kInf;
  if (!flat) {
    const double curvature = d.dot(hd);
    if (!slow || !(curvature > 0.0)) return -1.0;
    t = -slope / curvature;
  }
  const double tol = kRecession * d2;
  auto limit = [&](double slack, double rate) {  // slack >= 0 shrinking at `rate` > 0 per t
    if (rate > tol) t = std::min(t, std::max(0.0, slack) / rate);
  };
  for (int k = 0; k < m_; ++k) {
    if (row_kind_[k] == kSkip) continue;
    const double s = row_scale_[k];
    const double ax = p.A.row(k).dot(xnext_) * s, ad = p.A.row(k).dot(d) * s;
    if (is_lower_finite(p.lbA[k])) limit(ax - p.lbA[k] * s, -ad);
    if (is_upper_finite(p.ubA[k])) limit(p.ubA[k] * s - ax, ad);
  }
  for (int j = 0; j < n_; ++j) {
    if (is_lower_finite(p.lb[j])) limit(xnext_[j] - p.lb[j], -d[j]);
    if (is_upper_finite(p.ub[j])) limit(p.ub[j] - xnext_[j], d[j]);
  }
  return t;
}

// The next proximal iteration from the last one's Goldfarb-Idnani state: H + eps I, its
// factorisation and the constraints are unchanged, only g moved by dg = -eps (x_k+1 - x_k).
// On the same working set the minimiser and multipliers move by dx = -J2 J2' dg and
// du = R^-1 J1' dg, the directions compute_directions() forms for a normal, here for dg (in
// working coordinates). Then multipliers that turned negative are dropped and the method goes
// on adding violated constraints: O(n^2) for an unchanged set instead of re-adding all of it.
DualActiveSet::Outcome DualActiveSet::continue_proximal(const VectorX& g) noexcept {
  auto v = ak_.head(neff_);
  for (int i = 0; i < nd_; ++i) v[i] = dg_[dense_idx_[i]];
  for (int w = nd_; w < neff_; ++w) v[w] = dg_[wvar_[w]];
  if (implicit_) {
    // v = Leff^-1 dg, then d1 = Q1'v and z = Leff^-T (v - Q1 d1).
    if (nd_ > 0)
      L_.topLeftCorner(nd_, nd_).triangularView<Eigen::Lower>().solveInPlace(v.head(nd_));
    for (int w = nd_; w < neff_; ++w) v[w] /= sep_sqrt_[wvar_[w]];
    range_space_directions();
  } else if (neff_ <= kInlineDot) {
    with_dense_size(neff_, [&](auto N) {
      dense_dots<N()>(J_.data(), J_.outerStride(), v.data(), neff_, neff_, d_.data());
      combine_columns<N()>(J_.data(), J_.outerStride(), d_.data(), q_, neff_, z_.data());
    });
  } else {
    for (int c = 0; c < neff_; ++c) d_[c] = J_.col(c).head(neff_).dot(v);
    auto z = z_.head(neff_);
    z.setZero();
    for (int c = q_; c < neff_; ++c) z += J_.col(c).head(neff_) * d_[c];
  }
  if (q_ > 0) {
    r_.head(q_) = d_.head(q_);
    solve_upper(R_, r_inv_diag_.data(), q_, r_.data());
    u_.head(q_) += r_.head(q_);
  }
  step_primal(-1.0);
  // Separable variables outside the working space sit at their own minimisers -g_j / h_j.
  for (int s = 0; s < n_sep_; ++s) {
    const int j = sep_list_[s];
    if (wmap_[j] < 0) x_[j] = -g[j] / sep_h_[j];
  }
  if (!xd_.head(nd_).allFinite()) return Outcome::numerical_error;
  x_peak_ = std::max(x_peak_, x_norm());
  int q_eq = 0;
  while (q_eq < q_ && act_eq_[q_eq]) ++q_eq;
  if (!restore_dual_feasibility(q_eq)) return Outcome::numerical_error;
  return iterate();
}

// Semidefinite H: proximal-point outer iterations (Rockafellar's method; DAQP's treatment of
// semidefinite problems),
//     x_k+1 = argmin 0.5 x'Hx + g'x + eps/2 |x - x_k|^2   over the same constraints,
// each a strictly convex QP solved by the direct path on H + eps I (factorised once),
// continuing from the previous iteration's working set (continue_proximal()), or by the hot
// start's V and G when that settled the previous one. The KKT conditions of the subproblem are
// those of the original problem with the stationarity residual eps (x_k+1 - x_k), so x_k+1 = x_k is
// exactly optimal; the iteration stops when that residual is below tolerance (|g| + max H_ii |x|),
// the relative level to which the constraints hold, or below 1e-10 of it and no longer halving
// (rounding, or curvature far below eps). It starts from x_0 = 0, so the answer does not depend on
// the caller's guess: among the solutions of an equality-constrained problem it is the one of least
// norm (the component of x in null(H) and null(A) never moves from 0).
SolveInfo DualActiveSet::solve_proximal(const Problem& p, Eigen::Ref<VectorX> x,
                                        SolveInfo info) noexcept {
  int total_iterations = 0;
  auto finish = [&](SolverStatus status, const char* reason) {
    info.status = status;
    info.reason = reason;
    info.iterations = total_iterations;
    problem_ = nullptr;
    h_shift_ = 0.0;
    return info;
  };
  const double hmax = n_ > 0 ? p.H.diagonal().cwiseAbs().maxCoeff() : 0.0;
  prox_eps_ = kProximalWeight * (hmax > 0.0 ? hmax : 1.0);
  h_shift_ = prox_eps_;
  clear_working_set();
  // The shift changes the split into dense and separable variables only where a diagonal
  // entry was not positive; otherwise only the separable curvatures move. The constraints are
  // p's, which analyse() has accepted already.
  if ((p.H.diagonal().array() <= 0.0).any()) {
    analyse(p);
  } else {
    for (int s = 0; s < n_sep_; ++s) {
      const int j = sep_list_[s];
      sep_h_[j] = p.H(j, j) + h_shift_;
      sep_sqrt_[j] = std::sqrt(sep_h_[j]);
    }
  }
  neff_ = nd_;
  if (factorise(p) != Factor::ok) {
    warm_count_ = 0;
    // Which pivot and how far below zero, in the solver's own buffer (no allocation).
    const int variable = failed_pivot_ >= 0 ? dense_idx_[failed_pivot_] : -1;
    std::snprintf(reason_, sizeof reason_,
                  "H is not positive semidefinite: the Cholesky pivot of variable %d in H + eps I "
                  "(eps = %.3g) is %.3g, not positive, so H has an eigenvalue below -eps (the "
                  "problem is not convex)",
                  variable, prox_eps_, failed_value_);
    return finish(SolverStatus::numerical_error, reason_);
  }
  const double gmax = p.g.lpNorm<Eigen::Infinity>();
  xk_.setZero();
  bool warm = opt_.warm_start && warm_count_ > 0;
  bool gi_state = false;  // the last iteration left a Goldfarb-Idnani state to continue from
  int unbounded_steps = 0;
  double last_step = std::numeric_limits<double>::infinity();
  for (prox_iterations_ = 1;; ++prox_iterations_) {
    // dg = the change of the proximal gradient g - eps x_k since the last iteration.
    dg_ = prox_g_;
    prox_g_ = p.g - prox_eps_ * xk_;
    dg_ = prox_g_ - dg_;
    load_gradient(prox_g_);
    iterations_ = 0;
    Outcome outcome = Outcome::numerical_error;
    if (gi_state) {
      outcome = continue_proximal(prox_g_);
      hot_used_ = false;
      warm_used_ = true;
    }
    if (outcome != Outcome::ok) outcome = active_set(prox_g_, warm);
    // J_, R_ and the working set hold the Goldfarb-Idnani state unless the hot start settled
    // the iteration (it leaves V and chol(G) there).
    gi_state = outcome == Outcome::ok && !hot_used_;
    total_iterations += iterations_;
    if (outcome != Outcome::ok) {
      scatter_x(x);
      warm_count_ = 0;
      hot_valid_ = false;
      switch (outcome) {
        case Outcome::infeasible:
          return finish(SolverStatus::infeasible, kReasonInfeasible);
        case Outcome::max_iterations:
          return finish(SolverStatus::max_iterations, kReasonIterations);
        case Outcome::ok:
        case Outcome::numerical_error:
          break;
      }
      return finish(SolverStatus::numerical_error, kReasonStep);
    }
    if (!hot_used_) keep_active_set();
    warm = true;
    scatter_x(xnext_);
    // xk_ becomes the step d = x_k+1 - x_k, hd_ its curvature H d.
    xk_ = xnext_ - xk_;
    multiply_leading(p.H, n_, xk_, hd_);
    const double step = xk_.lpNorm<Eigen::Infinity>();
    const double xmax = xnext_.lpNorm<Eigen::Infinity>();
    if (!std::isfinite(step) || !std::isfinite(xmax)) {
      warm_count_ = 0;
      return finish(SolverStatus::numerical_error, kReasonNonFinite);
    }
    // Converged: the residual eps |d| is below tolerance of the gradient's scale, or
    // below kProximalStationarity of it and no longer halving: the rounding floor, or a
    // curvature lambda far below eps (rate eps / (eps + lambda)), where the objective still to
    // gain along d, about residual^2 / (2 lambda), is negligible for any lambda above the
    // zero-curvature level (along a direction of zero curvature the next centre jumps, see
    // below).
    const double residual = prox_eps_ * step, scale = gmax + hmax * xmax;
    if (residual <= opt_.tolerance * scale ||
        (residual <= kProximalStationarity * scale && step > 0.5 * last_step)) {
      break;
    }
    const bool slow = step > 0.5 * last_step;
    last_step = step;
    // The next centre moves on along d (line_step()): a proximal step covers only |g| / eps
    // of a direction of zero curvature (a slope of 1e-14 would need millions of iterations),
    // and converges at the rate eps / (eps + lambda) along a curvature lambda << eps. No
    // blocking constraint along a zero-curvature d on two steps in a row (the first may still
    // be the transient towards the ray): unbounded.
    const double ray = line_step(p, xk_, hd_, hmax, slow);
    unbounded_steps = ray == kInf ? unbounded_steps + 1 : 0;
    if (unbounded_steps >= 2) {
      x = xnext_;
      warm_count_ = 0;
      return finish(SolverStatus::unbounded, kReasonUnbounded);
    }
    if (prox_iterations_ >= opt_.max_proximal_iterations) {
      x = xnext_;
      warm_count_ = 0;
      return finish(SolverStatus::max_iterations, kReasonProximal);
    }
    if (ray > 0.0 && ray < kInf) {
      xk_ = xnext_ + ray * xk_;
    } else {
      xk_ = xnext_;
    }
  }
  x = xnext_;
  info.kkt_residual = stationarity(p, x);
  return finish(SolverStatus::optimal, nullptr);
}

SolveInfo DualActiveSet::solve(const Problem& p, Eigen::Ref<VectorX> x) noexcept {
  SolveInfo info;
  problem_ = &p;
  h_shift_ = 0.0;
  iterations_ = 0;
  warm_used_ = false;
  hot_used_ = false;
  hot_valid_ = false;
  prox_iterations_ = 0;
  prox_eps_ = 0.0;
  eq_rho_ = 0.0;
  max_iter_ = opt_.max_iterations;
  clear_working_set();

  auto finish = [&](SolverStatus status, const char* reason) {
    info.status = status;
    info.reason = reason;
    info.iterations = iterations_;
    problem_ = nullptr;
    return info;
  };

  if (!analyse(p)) {
    nd_ = 0;
    neff_ = 0;
    return finish(SolverStatus::infeasible, kReasonEmptyRow);
  }
  neff_ = nd_;
  // With equalities the factorisation is of the penalised Hessian (the same solution and
  // multipliers; definite when H is definite on the null space of the penalised equalities,
  // the usual case of a semidefinite problem with a unique solution, and whenever H is). A
  // pivot that is not positive or at the rounding level of H: semidefinite, or not convex; the
  // proximal path's factorisation of H + eps I tells them apart.
  if (equality_rows_ > 0) prepare_equality_penalty(p);
  if (factorise(p) != Factor::ok &&
      (eq_rho_ > 0.0 || !prepare_equality_penalty(p) || factorise(p) != Factor::ok)) {
    eq_rho_ = 0.0;
    return solve_proximal(p, x, info);
  }
  const VectorX& g = eq_rho_ > 0.0 ? eq_g_ : p.g;
  load_gradient(g);
  const Outcome outcome = active_set(g, opt_.warm_start);

  scatter_x(x);
  switch (outcome) {
    case Outcome::ok: {
      info.kkt_residual = stationarity(p, x);
      if (!hot_used_) keep_active_set();
      if (!x.allFinite()) {
        warm_count_ = 0;
        return finish(SolverStatus::numerical_error, kReasonNonFinite);
      }
      return finish(SolverStatus::optimal, nullptr);
    }
    case Outcome::infeasible:
      warm_count_ = 0;
      return finish(SolverStatus::infeasible, kReasonInfeasible);
    case Outcome::max_iterations:
      warm_count_ = 0;
      return finish(SolverStatus::max_iterations, kReasonIterations);
    case Outcome::numerical_error:
      break;
  }
  warm_count_ = 0;
  return finish(SolverStatus::numerical_error, kReasonStep);
}

}  // namespace vfkit::qp
