// Gabor-bank orientation (paper 3.2.1). See orient2d.h for the reading of eq. 2 and the basis.
#include "orient2d.h"

#include <hairgraph/node.h>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <Eigen/SVD>
#include <opencv2/imgproc.hpp>

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace hairgraph {

namespace detail {

// Columns processed together in the combine/reduce step: keeps n x kChunk responses in L1.
constexpr int kChunk = 64;

// Work buffers of one thread; sized on first use, reused afterwards.
struct OrientWorkspace {
  std::vector<float> basis;  // R rows of `stride` floats: basis responses of one image row
  std::vector<float> resp;   // n rows of kChunk floats: F for a chunk of columns
  std::vector<float> best, best_idx, conf;
  void reserve(int R, int n, int stride) {
    size_t nb = size_t(R) * stride;
    if (basis.size() < nb) basis.assign(nb, 0.f);
    size_t nr = size_t(n) * kChunk;
    if (resp.size() < nr) resp.assign(nr, 0.f);
    if (best.size() < size_t(kChunk)) {
      best.assign(kChunk, 0.f);
      best_idx.assign(kChunk, 0.f);
      conf.assign(kChunk, 0.f);
    }
  }
};

// out_r[x] = sum_taps B_r[tap] * in[row + dy][x + dx] for x in [xs, xe), every basis filter r.
// Written so the compiler vectorises the x loop; compiled twice (baseline and AVX2+FMA).
__attribute__((always_inline)) inline void convolveRow(const float* __restrict in, size_t in_stride,
                                                       const float* __restrict taps, int R, int K,
                                                       int xs, int xe, float* __restrict out,
                                                       size_t out_stride) {
  const int KK = K * K;
  for (int r = 0; r < R; ++r) {
    float* __restrict o = out + r * out_stride;
    const float* tr = taps + size_t(r) * KK;
    for (int x = xs; x < xe; ++x) o[x] = 0.f;
    for (int dy = 0; dy < K; ++dy) {
      const float* src = in + dy * in_stride;
      const float* t = tr + dy * K;
      // Three taps per sweep: fewer loads/stores of the accumulator row.
      int dx = 0;
      for (; dx + 2 < K; dx += 3) {
        const float c0 = t[dx], c1 = t[dx + 1], c2 = t[dx + 2];
        const float* __restrict s = src + dx;
        for (int x = xs; x < xe; ++x) o[x] += c0 * s[x] + c1 * s[x + 1] + c2 * s[x + 2];
      }
      for (; dx < K; ++dx) {
        const float c = t[dx];
        const float* __restrict s = src + dx;
        for (int x = xs; x < xe; ++x) o[x] += c * s[x];
      }
    }
  }
}

// For columns [0, m) of a chunk: F_theta = |sum_r W[theta][r] basis_r| (or |basis_theta| when
// direct), then argmax and eq. 3's confidence.
__attribute__((always_inline)) inline void reduceChunk(
    const float* __restrict basis, size_t basis_stride, const float* __restrict W, int R, int n,
    bool direct, int m, float* __restrict resp, float* __restrict best, float* __restrict best_idx,
    float* __restrict conf) {
  for (int t = 0; t < n; ++t) {
    float* __restrict f = resp + t * kChunk;
    if (direct) {
      const float* b = basis + t * basis_stride;
      for (int x = 0; x < m; ++x) f[x] = std::fabs(b[x]);
      continue;
    }
    const float* w = W + size_t(t) * R;
    {
      const float w0 = w[0];
      const float* __restrict b0 = basis;
      for (int x = 0; x < m; ++x) f[x] = w0 * b0[x];
    }
    int r = 1;
    for (; r + 1 < R; r += 2) {
      const float wa = w[r], wb = w[r + 1];
      const float* __restrict ba = basis + r * basis_stride;
      const float* __restrict bb = basis + (r + 1) * basis_stride;
      for (int x = 0; x < m; ++x) f[x] += wa * ba[x] + wb * bb[x];
    }
    for (; r < R; ++r) {
      const float wa = w[r];
      const float* __restrict ba = basis + r * basis_stride;
      for (int x = 0; x < m; ++x) f[x] += wa * ba[x];
    }
    for (int x = 0; x < m; ++x) f[x] = std::fabs(f[x]);
  }
  for (int x = 0; x < m; ++x) {
    best[x] = resp[x];
    best_idx[x] = 0.f;
    conf[x] = 0.f;
  }
  for (int t = 1; t < n; ++t) {
    const float* f = resp + t * kChunk;
    const float ft = float(t);
    for (int x = 0; x < m; ++x) {
      const bool gt = f[x] > best[x];  // strict: the first maximum wins ties
      best[x] = gt ? f[x] : best[x];
      best_idx[x] = gt ? ft : best_idx[x];
    }
  }
  const float nf = float(n);
  for (int t = 0; t < n; ++t) {
    const float* f = resp + t * kChunk;
    const float ft = float(t);
    for (int x = 0; x < m; ++x) {
      const float d = std::fabs(ft - best_idx[x]);
      const float dist = std::min(d, nf - d);  // undirected, in bins
      conf[x] += dist * std::sqrt(std::max(best[x] - f[x], 0.f));
    }
  }
}

void convolveRowBase(const float* in, size_t in_stride, const float* taps, int R, int K, int xs,
                     int xe, float* out, size_t out_stride) {
  convolveRow(in, in_stride, taps, R, K, xs, xe, out, out_stride);
}
void reduceChunkBase(const float* basis, size_t basis_stride, const float* W, int R, int n,
                     bool direct, int m, float* resp, float* best, float* best_idx, float* conf) {
  reduceChunk(basis, basis_stride, W, R, n, direct, m, resp, best, best_idx, conf);
}

// AVX2 + FMA, register blocked: 16 columns (two vectors) x NB filters per sweep over the taps,
// so each input load feeds 2 NB multiply-adds. Writes whole 16-column groups (buffers have slack).
template <int NB>
__attribute__((target("avx2,fma"), always_inline)) inline void convolveBlockAvx2(
    const float* in, size_t in_stride, const float* taps, int K, int xs, int xe, float* out,
    size_t out_stride) {
  const int KK = K * K;
  for (int x = xs; x < xe; x += 16) {
    __m256 a0[NB], a1[NB];
    for (int j = 0; j < NB; ++j) a0[j] = a1[j] = _mm256_setzero_ps();
    for (int dy = 0; dy < K; ++dy) {
      const float* src = in + dy * in_stride + x;
      const float* t = taps + dy * K;
      for (int dx = 0; dx < K; ++dx) {
        const __m256 s0 = _mm256_loadu_ps(src + dx), s1 = _mm256_loadu_ps(src + dx + 8);
        for (int j = 0; j < NB; ++j) {
          const __m256 c = _mm256_broadcast_ss(t + j * KK + dx);
          a0[j] = _mm256_fmadd_ps(c, s0, a0[j]);
          a1[j] = _mm256_fmadd_ps(c, s1, a1[j]);
        }
      }
    }
    for (int j = 0; j < NB; ++j) {
      _mm256_storeu_ps(out + j * out_stride + x, a0[j]);
      _mm256_storeu_ps(out + j * out_stride + x + 8, a1[j]);
    }
  }
}

// Same for point-symmetric filters (B(-o) = B(o)): the two inputs of a tap pair are added once
// and shared by the NB filters, halving the multiply-adds.
template <int NB>
__attribute__((target("avx2,fma"), always_inline)) inline void convolveBlockSymAvx2(
    const float* in, size_t in_stride, const float* taps, int K, int xs, int xe, float* out,
    size_t out_stride) {
  const int KK = K * K, half = KK / 2, last = K - 1;
  for (int x = xs; x < xe; x += 16) {
    __m256 a0[NB], a1[NB];
    {
      const float* cen = in + (K / 2) * in_stride + x + K / 2;
      const __m256 s0 = _mm256_loadu_ps(cen), s1 = _mm256_loadu_ps(cen + 8);
      for (int j = 0; j < NB; ++j) {
        const __m256 c = _mm256_broadcast_ss(taps + j * KK + half);
        a0[j] = _mm256_mul_ps(c, s0);
        a1[j] = _mm256_mul_ps(c, s1);
      }
    }
    // Taps i < half in row-major order: rows 0 .. K/2 - 1 whole, then half of row K/2.
    for (int i = 0, dy = 0, dx = 0; i < half; ++i, dx = dx + 1 == K ? (++dy, 0) : dx + 1) {
      const float* p = in + dy * in_stride + x + dx;
      const float* q = in + (last - dy) * in_stride + x + (last - dx);
      const __m256 s0 = _mm256_add_ps(_mm256_loadu_ps(p), _mm256_loadu_ps(q));
      const __m256 s1 = _mm256_add_ps(_mm256_loadu_ps(p + 8), _mm256_loadu_ps(q + 8));
      for (int j = 0; j < NB; ++j) {
        const __m256 c = _mm256_broadcast_ss(taps + j * KK + i);
        a0[j] = _mm256_fmadd_ps(c, s0, a0[j]);
        a1[j] = _mm256_fmadd_ps(c, s1, a1[j]);
      }
    }
    for (int j = 0; j < NB; ++j) {
      _mm256_storeu_ps(out + j * out_stride + x, a0[j]);
      _mm256_storeu_ps(out + j * out_stride + x + 8, a1[j]);
    }
  }
}

template <bool Sym, int NB>
__attribute__((target("avx2,fma"), always_inline)) inline void convolveBlock(
    const float* in, size_t in_stride, const float* taps, int K, int xs, int xe, float* out,
    size_t out_stride) {
  if (Sym)
    convolveBlockSymAvx2<NB>(in, in_stride, taps, K, xs, xe, out, out_stride);
  else
    convolveBlockAvx2<NB>(in, in_stride, taps, K, xs, xe, out, out_stride);
}

template <bool Sym>
__attribute__((target("avx2,fma"))) void convolveRowAvx2T(const float* in, size_t in_stride,
                                                          const float* taps, int R, int K, int xs,
                                                          int xe, float* out, size_t out_stride) {
  const int KK = K * K;
  int r = 0;
  for (; r + 6 <= R; r += 6)
    convolveBlock<Sym, 6>(in, in_stride, taps + r * KK, K, xs, xe, out + r * out_stride,
                          out_stride);
  const float* t = taps + r * KK;
  float* o = out + r * out_stride;
  switch (R - r) {
    case 5:
      convolveBlock<Sym, 5>(in, in_stride, t, K, xs, xe, o, out_stride);
      break;
    case 4:
      convolveBlock<Sym, 4>(in, in_stride, t, K, xs, xe, o, out_stride);
      break;
    case 3:
      convolveBlock<Sym, 3>(in, in_stride, t, K, xs, xe, o, out_stride);
      break;
    case 2:
      convolveBlock<Sym, 2>(in, in_stride, t, K, xs, xe, o, out_stride);
      break;
    case 1:
      convolveBlock<Sym, 1>(in, in_stride, t, K, xs, xe, o, out_stride);
      break;
    default:
      break;
  }
}

void convolveRowAvx2(const float* in, size_t in_stride, const float* taps, int R, int K, int xs,
                     int xe, float* out, size_t out_stride, bool symmetric) {
  if (symmetric)
    convolveRowAvx2T<true>(in, in_stride, taps, R, K, xs, xe, out, out_stride);
  else
    convolveRowAvx2T<false>(in, in_stride, taps, R, K, xs, xe, out, out_stride);
}

// |f| into resp[t], running max and argmax.
__attribute__((target("avx2,fma"), always_inline)) inline void takeResponse(__m256 f, int t,
                                                                            float* resp,
                                                                            __m256& best,
                                                                            __m256& idx) {
  f = _mm256_andnot_ps(_mm256_set1_ps(-0.0f), f);
  _mm256_storeu_ps(resp + t * 8, f);
  const __m256 gt = _mm256_cmp_ps(f, best, _CMP_GT_OQ);  // strict: the first maximum wins
  best = _mm256_blendv_ps(best, f, gt);
  idx = _mm256_blendv_ps(idx, _mm256_set1_ps(float(t)), gt);
}

// Eq. 3 for 8 columns: sum_t d(t, best) sqrt(F(best) - F(t)), d in bins (undirected).
__attribute__((target("avx2,fma"), always_inline)) inline __m256 confidenceAvx2(
    const float* resp, int n, __m256 best, __m256 idx, __m256 nf, __m256 sign) {
  // sqrt(x) = x * rsqrt(x) with one Newton step (~1e-7 relative; x = 0 gives 0): several
  // times the throughput of vsqrtps.
  __m256 c0 = _mm256_setzero_ps(), c1 = _mm256_setzero_ps();
  __m256 tv = _mm256_setzero_ps();
  const __m256 one = _mm256_set1_ps(1.f), half = _mm256_set1_ps(0.5f),
               three_halves = _mm256_set1_ps(1.5f);
  const __m256 tiny = _mm256_set1_ps(1e-30f);
  for (int t = 0; t < n; ++t) {
    const __m256 diff =
        _mm256_max_ps(_mm256_sub_ps(best, _mm256_loadu_ps(resp + t * 8)), _mm256_setzero_ps());
    __m256 y = _mm256_rsqrt_ps(_mm256_max_ps(diff, tiny));
    y = _mm256_mul_ps(
        y, _mm256_fnmadd_ps(_mm256_mul_ps(half, diff), _mm256_mul_ps(y, y), three_halves));
    const __m256 root = _mm256_mul_ps(diff, y);
    const __m256 d = _mm256_andnot_ps(sign, _mm256_sub_ps(tv, idx));
    const __m256 dist = _mm256_min_ps(d, _mm256_sub_ps(nf, d));
    if (t & 1)
      c1 = _mm256_fmadd_ps(dist, root, c1);
    else
      c0 = _mm256_fmadd_ps(dist, root, c0);
    tv = _mm256_add_ps(tv, one);
  }
  return _mm256_add_ps(c0, c1);
}

// AVX2 + FMA reduce, 8 columns at a time: responses of 8 orientations per sweep over the basis,
// running max/argmax, then eq. 3. Writes round_up(m, 8) columns of best_idx and conf.
__attribute__((target("avx2,fma"))) void reduceChunkAvx2(const float* basis, size_t basis_stride,
                                                         const float* W, int R, int n, bool direct,
                                                         int m, float* resp, float* /*best*/,
                                                         float* best_idx, float* conf) {
  const __m256 sign = _mm256_set1_ps(-0.0f);
  const __m256 nf = _mm256_set1_ps(float(n));
  for (int x = 0; x < m; x += 8) {
    __m256 best = _mm256_set1_ps(-1.f), idx = _mm256_setzero_ps();
    if (direct) {
      for (int t = 0; t < n; ++t)
        takeResponse(_mm256_loadu_ps(basis + t * basis_stride + x), t, resp, best, idx);
    } else {
      int t = 0;
      for (; t + 8 <= n; t += 8) {
        __m256 acc[8];
        for (int j = 0; j < 8; ++j) acc[j] = _mm256_setzero_ps();
        for (int r = 0; r < R; ++r) {
          const __m256 b = _mm256_loadu_ps(basis + r * basis_stride + x);
          for (int j = 0; j < 8; ++j)
            acc[j] = _mm256_fmadd_ps(_mm256_broadcast_ss(W + (t + j) * R + r), b, acc[j]);
        }
        for (int j = 0; j < 8; ++j) takeResponse(acc[j], t + j, resp, best, idx);
      }
      for (; t < n; ++t) {
        __m256 acc = _mm256_setzero_ps();
        for (int r = 0; r < R; ++r)
          acc = _mm256_fmadd_ps(_mm256_broadcast_ss(W + t * R + r),
                                _mm256_loadu_ps(basis + r * basis_stride + x), acc);
        takeResponse(acc, t, resp, best, idx);
      }
    }
    const __m256 c = confidenceAvx2(resp, n, best, idx, nf, sign);
    _mm256_storeu_ps(best_idx + x, idx);
    _mm256_storeu_ps(conf + x, c);
  }
}

// ---- Even/odd basis (see the constructor): distinct-tap sums shared by every filter. ----
constexpr int kMaxKernel = 15;
constexpr int kMaxRad = kMaxKernel / 2;

template <int NB>
__attribute__((target("avx2,fma"), always_inline)) inline void applyDistinctTaps(
    const __m256* sums, int T, const float* taps, float* out, size_t out_stride, int x) {
  __m256 a0[NB], a1[NB];
  for (int j = 0; j < NB; ++j) a0[j] = a1[j] = _mm256_setzero_ps();
  for (int t = 0; t < T; ++t) {
    const __m256 s0 = sums[2 * t], s1 = sums[2 * t + 1];
    for (int j = 0; j < NB; ++j) {
      const __m256 c = _mm256_broadcast_ss(taps + j * T + t);
      a0[j] = _mm256_fmadd_ps(c, s0, a0[j]);
      a1[j] = _mm256_fmadd_ps(c, s1, a1[j]);
    }
  }
  for (int j = 0; j < NB; ++j) {
    _mm256_storeu_ps(out + j * out_stride + x, a0[j]);
    _mm256_storeu_ps(out + j * out_stride + x + 8, a1[j]);
  }
}

__attribute__((target("avx2,fma"), always_inline)) inline void applyFilters(
    const __m256* sums, int T, const float* taps, int R, float* out, size_t out_stride, int x) {
  int r = 0;
  for (; r + 6 <= R; r += 6)
    applyDistinctTaps<6>(sums, T, taps + r * T, out + r * out_stride, out_stride, x);
  const float* t = taps + r * T;
  float* o = out + r * out_stride;
  switch (R - r) {
    case 5:
      applyDistinctTaps<5>(sums, T, t, o, out_stride, x);
      break;
    case 4:
      applyDistinctTaps<4>(sums, T, t, o, out_stride, x);
      break;
    case 3:
      applyDistinctTaps<3>(sums, T, t, o, out_stride, x);
      break;
    case 2:
      applyDistinctTaps<2>(sums, T, t, o, out_stride, x);
      break;
    case 1:
      applyDistinctTaps<1>(sums, T, t, o, out_stride, x);
      break;
    default:
      break;
  }
}

// Basis responses of one row: Re filters even in rows and columns (taps for |dr|, |dc| <= rad),
// then Ro odd ones (|dr|, |dc| in 1 .. rad). 16 columns per step; whole groups are written.
__attribute__((target("avx2,fma"))) void convolveEvenOddAvx2(const float* in, size_t in_stride,
                                                             const float* ee_taps, int Re,
                                                             const float* oo_taps, int Ro, int K,
                                                             int xs, int xe, float* out,
                                                             size_t out_stride) {
  const int rad = K / 2;
  const int Te = (rad + 1) * (rad + 1), To = rad * rad;
  __m256 se[2 * (kMaxRad + 1) * (kMaxRad + 1)], so[2 * kMaxRad * kMaxRad + 2];
  const float* c = in + rad * in_stride + rad;  // the output pixel's centre
  for (int x = xs; x < xe; x += 16) {
    for (int h = 0; h < 2; ++h) {
      const float* p = c + x + 8 * h;
      for (int a = 0; a <= rad; ++a) {
        const float* up = p - a * in_stride;
        const float* dn = p + a * in_stride;
        for (int b = 0; b <= rad; ++b) {
          __m256 e;
          if (a == 0 && b == 0)
            e = _mm256_loadu_ps(p);
          else if (a == 0)
            e = _mm256_add_ps(_mm256_loadu_ps(p - b), _mm256_loadu_ps(p + b));
          else if (b == 0)
            e = _mm256_add_ps(_mm256_loadu_ps(up), _mm256_loadu_ps(dn));
          else {
            const __m256 ul = _mm256_loadu_ps(up - b), ur = _mm256_loadu_ps(up + b);
            const __m256 dl = _mm256_loadu_ps(dn - b), dr = _mm256_loadu_ps(dn + b);
            e = _mm256_add_ps(_mm256_add_ps(ul, ur), _mm256_add_ps(dl, dr));
            // O at (+a, +b) is down-right: in(a,b) - in(a,-b) - in(-a,b) + in(-a,-b).
            so[2 * ((a - 1) * rad + (b - 1)) + h] =
                _mm256_sub_ps(_mm256_add_ps(dr, ul), _mm256_add_ps(dl, ur));
          }
          se[2 * (a * (rad + 1) + b) + h] = e;
        }
      }
    }
    applyFilters(se, Te, ee_taps, Re, out, out_stride, x);
    applyFilters(so, To, oo_taps, Ro, out + size_t(Re) * out_stride, out_stride, x);
  }
}

// Reduce with the even/odd basis: orientation i (0 .. n/2) is |e_i + o_i|, its mirror n - i is
// |e_i - o_i|. w_half: rows of R weights (E then O), padded to a multiple of 4 rows with zeros.
__attribute__((target("avx2,fma"))) void reduceEvenOddAvx2(const float* basis, size_t basis_stride,
                                                           const float* w_half, int half, int Re,
                                                           int Ro, int n, int m, float* resp,
                                                           float* best_idx, float* conf) {
  const int R = Re + Ro;
  const __m256 sign = _mm256_set1_ps(-0.0f);
  const __m256 nf = _mm256_set1_ps(float(n));
  for (int x = 0; x < m; x += 8) {
    __m256 best = _mm256_set1_ps(-1.f), idx = _mm256_setzero_ps();
    for (int i0 = 0; i0 < half; i0 += 4) {
      __m256 e[4], o[4];
      for (int j = 0; j < 4; ++j) e[j] = o[j] = _mm256_setzero_ps();
      const float* w = w_half + size_t(i0) * R;
      for (int r = 0; r < Re; ++r) {
        const __m256 b = _mm256_loadu_ps(basis + r * basis_stride + x);
        for (int j = 0; j < 4; ++j)
          e[j] = _mm256_fmadd_ps(_mm256_broadcast_ss(w + j * R + r), b, e[j]);
      }
      for (int r = Re; r < R; ++r) {
        const __m256 b = _mm256_loadu_ps(basis + r * basis_stride + x);
        for (int j = 0; j < 4; ++j)
          o[j] = _mm256_fmadd_ps(_mm256_broadcast_ss(w + j * R + r), b, o[j]);
      }
      for (int j = 0; j < 4 && i0 + j < half; ++j) {
        const int i = i0 + j, mi = n - i;
        takeResponse(_mm256_add_ps(e[j], o[j]), i, resp, best, idx);
        if (i > 0 && mi != i) takeResponse(_mm256_sub_ps(e[j], o[j]), mi, resp, best, idx);
      }
    }
    _mm256_storeu_ps(best_idx + x, idx);
    _mm256_storeu_ps(conf + x, confidenceAvx2(resp, n, best, idx, nf, sign));
  }
}

bool g_use_simd = true;

bool haveAvx2() {
  static const bool yes = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return yes && g_use_simd;
}

void useSimd(bool enabled) { g_use_simd = enabled; }

}  // namespace detail

double gaborValue(double dc, double dr, double theta, const Orient2dParams& p) {
  const double s = std::sin(theta), c = std::cos(theta);
  const double u = dc * s + dr * c;  // across the line (its normal)
  const double v = dc * c - dr * s;  // along the line
  const double a = u / p.sigma_u, b = v / p.sigma_v;
  return std::exp(-0.5 * (a * a + b * b)) * std::cos(2.0 * M_PI * u / p.lambda);
}

cv::Mat gaborKernel(double theta, const Orient2dParams& p, bool zero_mean) {
  const int K = p.kernel, r = K / 2, ss = std::max(1, p.supersample);
  cv::Mat k(K, K, CV_32F);
  double sum = 0.0;
  for (int y = 0; y < K; ++y)
    for (int x = 0; x < K; ++x) {
      double acc = 0.0;
      for (int sy = 0; sy < ss; ++sy)
        for (int sx = 0; sx < ss; ++sx) {
          const double dc = x - r + (sx + 0.5) / ss - 0.5;
          const double dr = y - r + (sy + 0.5) / ss - 0.5;
          acc += gaborValue(dc, dr, theta, p);
        }
      acc /= double(ss) * ss;
      k.at<float>(y, x) = float(acc);
      sum += acc;
    }
  if (zero_mean) k -= float(sum / (K * K));
  return k;
}

double orientationDistance(double a, double b) {
  double d = std::fmod(std::fabs(a - b), M_PI);
  return std::min(d, M_PI - d);
}

struct OrientationFilter::Impl {
  int K = 9, R = 0, n = 32;
  bool direct = false;
  bool symmetric = false;     // every filter has B(-o) = B(o)
  std::vector<float> taps;    // R x K*K basis filters
  std::vector<float> W;       // n x R weights
  int Re = 0, Ro = 0;         // basis filters even / odd under a row flip (E first)
  int half = 0;               // orientations 0 .. n/2 carry the weights; n - i is i's mirror
  std::vector<float> w_half;  // half x R weights
  std::vector<float> ee_taps, oo_taps;  // distinct taps of the E and O filters
  bool even_odd = false;                // use the even/odd SIMD kernels
  cv::Mat padded;                       // (bh + K - 1) x stride, zero border
  cv::Mat angle, conf;                  // bbox-local pass output
  std::vector<int> xs, xe;              // per-row mask span in the bbox
  tbb::enumerable_thread_specific<detail::OrientWorkspace> ws;

  cv::Mat vc, vs, v_angle, v_mag;  // doubled-angle field for the smoothing
  void runPass(const cv::Mat& mask_roi);
  void smoothField(const cv::Mat& mask_roi, double sigma);
};

OrientationFilter::OrientationFilter(const Orient2dParams& p) : p_(p), impl_(new Impl) {
  if (p.kernel < 1 || p.kernel % 2 == 0) throw Error("orient2d: kernel size must be odd and >= 1");
  if (p.orientations < 2) throw Error("orient2d: need at least 2 orientations");
  if (p.sigma_u <= 0 || p.sigma_v <= 0 || p.lambda <= 0)
    throw Error("orient2d: sigma_u, sigma_v and lambda must be > 0");
  if (p.refine < 0) throw Error("orient2d: refine must be >= 0");
  if (p.smooth < 0) throw Error("orient2d: smooth must be >= 0");
  Impl& m = *impl_;
  m.K = p.kernel;
  m.n = p.orientations;
  const int KK = m.K * m.K;
  for (int i = 0; i < m.n; ++i) kernels_.push_back(gaborKernel(i * M_PI / m.n, p, true));

  // Split the bank into the parts even (E) and odd (O) under a flip of the rows: the row flip
  // maps the kernel at theta to the one at pi - theta, so K_i = E_i + O_i, K_{n-i} = E_i - O_i.
  // E is symmetric, O antisymmetric in both rows and columns (the kernels are point symmetric):
  // E has (r+1)^2 distinct taps, O r^2, and a mirrored pair of orientations shares its sums.
  const int K = m.K, rad = K / 2;
  Eigen::MatrixXd even(m.n, KK), odd(m.n, KK);
  for (int i = 0; i < m.n; ++i)
    for (int y = 0; y < K; ++y)
      for (int x = 0; x < K; ++x) {
        const double a = kernels_[i].at<float>(y, x), b = kernels_[i].at<float>(K - 1 - y, x);
        even(i, y * K + x) = 0.5 * (a + b);
        odd(i, y * K + x) = 0.5 * (a - b);
      }
  Eigen::JacobiSVD<Eigen::MatrixXd> se(even, Eigen::ComputeThinU | Eigen::ComputeThinV);
  Eigen::JacobiSVD<Eigen::MatrixXd> so(odd, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd& sve = se.singularValues();
  const Eigen::VectorXd& svo = so.singularValues();
  const double total = sve.squaredNorm() + svo.squaredNorm();
  int Re = int(sve.size()), Ro = int(svo.size());
  double tail = 0.0;
  if (p.basis_tolerance > 0 && total > 0) {
    // Drop the smallest singular values of either part while the bank's error stays in bounds.
    while (Re + Ro > 1) {
      const double ce = Re > 0 ? sve(Re - 1) : 1e300, co = Ro > 0 ? svo(Ro - 1) : 1e300;
      const double c = std::min(ce, co);
      if (std::sqrt((tail + c * c) / total) > p.basis_tolerance) break;
      tail += c * c;
      (ce <= co ? Re : Ro) -= 1;
    }
  }
  // The basis only pays when it is smaller than the bank.
  m.direct = p.basis_tolerance <= 0 || Re + Ro >= m.n;
  if (m.direct) {
    m.R = m.n;
    m.taps.resize(size_t(m.n) * KK);
    for (int i = 0; i < m.n; ++i)
      for (int j = 0; j < KK; ++j) m.taps[size_t(i) * KK + j] = kernels_[i].at<float>(j / K, j % K);
  } else {
    basis_error_ = std::sqrt(tail / total);
    m.R = Re + Ro;
    m.Re = Re;
    m.Ro = Ro;
    m.taps.resize(size_t(m.R) * KK);
    m.W.assign(size_t(m.n) * m.R, 0.f);
    for (int r = 0; r < Re; ++r)
      for (int j = 0; j < KK; ++j) m.taps[size_t(r) * KK + j] = float(se.matrixV()(j, r));
    for (int r = 0; r < Ro; ++r)
      for (int j = 0; j < KK; ++j) m.taps[size_t(Re + r) * KK + j] = float(so.matrixV()(j, r));
    for (int i = 0; i < m.n; ++i) {
      for (int r = 0; r < Re; ++r) m.W[size_t(i) * m.R + r] = float(se.matrixU()(i, r) * sve(r));
      for (int r = 0; r < Ro; ++r)
        m.W[size_t(i) * m.R + Re + r] = float(so.matrixU()(i, r) * svo(r));
    }
    // Distinct taps, quadrant dr, dc >= 0 (dr, dc >= 1 for O), row-major: see convolveEvenOddAvx2.
    m.ee_taps.clear();
    m.oo_taps.clear();
    for (int r = 0; r < Re; ++r)
      for (int a = 0; a <= rad; ++a)
        for (int b = 0; b <= rad; ++b)
          m.ee_taps.push_back(m.taps[size_t(r) * KK + (rad + a) * K + rad + b]);
    for (int r = 0; r < Ro; ++r)
      for (int a = 1; a <= rad; ++a)
        for (int b = 1; b <= rad; ++b)
          m.oo_taps.push_back(m.taps[size_t(Re + r) * KK + (rad + a) * K + rad + b]);
    // Weights of orientations 0 .. n/2 (the others are their mirrors), E then O.
    m.half = m.n / 2 + 1;
    m.w_half.assign(size_t((m.half + 3) / 4 * 4) * m.R, 0.f);  // zero rows pad to 4
    for (int i = 0; i < m.half; ++i)
      for (int r = 0; r < m.R; ++r) m.w_half[size_t(i) * m.R + r] = m.W[size_t(i) * m.R + r];
  }
  basis_size_ = m.R;
  // The kernels are point symmetric, and so is any combination of them: check, then use it.
  double asym = 0.0, peak = 0.0;
  for (int rr = 0; rr < m.R; ++rr)
    for (int j = 0; j < KK; ++j) {
      asym = std::max(asym, double(std::fabs(m.taps[size_t(rr) * KK + j] -
                                             m.taps[size_t(rr) * KK + KK - 1 - j])));
      peak = std::max(peak, double(std::fabs(m.taps[size_t(rr) * KK + j])));
    }
  m.symmetric = asym <= 1e-6 * peak;
  m.even_odd = !m.direct && m.symmetric && K <= detail::kMaxKernel;
}

OrientationFilter::~OrientationFilter() = default;

void OrientationFilter::Impl::runPass(const cv::Mat& mask_roi) {
  const int bh = angle.rows, bw = angle.cols;
  const size_t in_stride = padded.step1();
  const int basis_stride = ((bw + 15) & ~15) + 16;  // slack for 16-column groups
  const bool avx2 = detail::haveAvx2();
  const float bin = float(M_PI / n);
  tbb::parallel_for(tbb::blocked_range<int>(0, bh, 4), [&](const tbb::blocked_range<int>& rows) {
    detail::OrientWorkspace& w = ws.local();
    w.reserve(R, n, basis_stride);
    for (int y = rows.begin(); y < rows.end(); ++y) {
      float* arow = angle.ptr<float>(y);
      float* crow = conf.ptr<float>(y);
      std::fill(arow, arow + bw, 0.f);
      std::fill(crow, crow + bw, 0.f);
      const int x0 = xs[y], x1 = xe[y];
      if (x0 >= x1) continue;
      const float* in = padded.ptr<float>(y);
      if (avx2 && even_odd)
        detail::convolveEvenOddAvx2(in, in_stride, ee_taps.data(), Re, oo_taps.data(), Ro, K, x0,
                                    x1, w.basis.data(), basis_stride);
      else if (avx2)
        detail::convolveRowAvx2(in, in_stride, taps.data(), R, K, x0, x1, w.basis.data(),
                                basis_stride, symmetric);
      else
        detail::convolveRowBase(in, in_stride, taps.data(), R, K, x0, x1, w.basis.data(),
                                basis_stride);
      const uchar* mrow = mask_roi.ptr<uchar>(y);
      for (int c0 = x0; c0 < x1; c0 += detail::kChunk) {
        const int m = std::min(detail::kChunk, x1 - c0);
        const float* b = w.basis.data() + c0;
        if (avx2 && even_odd)
          detail::reduceEvenOddAvx2(b, basis_stride, w_half.data(), half, Re, Ro, n, m,
                                    w.resp.data(), w.best_idx.data(), w.conf.data());
        else if (avx2)
          detail::reduceChunkAvx2(b, basis_stride, W.data(), R, n, direct, m, w.resp.data(),
                                  w.best.data(), w.best_idx.data(), w.conf.data());
        else
          detail::reduceChunkBase(b, basis_stride, W.data(), R, n, direct, m, w.resp.data(),
                                  w.best.data(), w.best_idx.data(), w.conf.data());
        for (int x = 0; x < m; ++x) {
          if (!mrow[c0 + x]) continue;
          arow[c0 + x] = w.best_idx[x] * bin;
          crow[c0 + x] = w.conf[x] * bin;
        }
      }
    }
  });
}

void OrientationFilter::compute(const cv::Mat& grey, const cv::Mat& mask, OrientMap& out) {
  if (grey.empty() || grey.channels() != 1 || (grey.depth() != CV_8U && grey.depth() != CV_32F))
    throw Error("orient2d: image must be a non-empty single-channel 8-bit or float image");
  if (mask.size() != grey.size() || mask.type() != CV_8UC1)
    throw Error("orient2d: mask must be 8-bit single-channel and the image's size");
  Impl& m = *impl_;
  out.angle.create(grey.size(), CV_32F);
  out.confidence.create(grey.size(), CV_32F);
  out.angle.setTo(0);
  out.confidence.setTo(0);
  const cv::Rect box = cv::boundingRect(mask);
  if (box.empty()) return;

  const int K = m.K, r = K / 2;
  const int bh = box.height, bw = box.width;
  const int pw = ((bw + K - 1 + 15) & ~15) + 16;  // row stride with slack for vector tails
  if (m.padded.rows != bh + K - 1 || m.padded.cols != pw)
    m.padded = cv::Mat::zeros(bh + K - 1, pw, CV_32F);
  m.angle.create(bh, bw, CV_32F);
  m.conf.create(bh, bw, CV_32F);
  const cv::Mat mask_roi = mask(box);
  m.xs.assign(bh, 0);
  m.xe.assign(bh, 0);
  for (int y = 0; y < bh; ++y) {
    const uchar* mr = mask_roi.ptr<uchar>(y);
    int a = 0, b = bw;
    while (a < bw && !mr[a]) ++a;
    while (b > a && !mr[b - 1]) --b;
    m.xs[y] = a;
    m.xe[y] = b;
  }

  // Pass 0 input: the segmented image (zero outside the mask), in [0, 1] for 8-bit input.
  const double scale = grey.depth() == CV_8U ? 1.0 / 255.0 : 1.0;
  cv::Mat interior = m.padded(cv::Rect(r, r, bw, bh));
  grey(box).convertTo(interior, CV_32F, scale);
  for (int y = 0; y < bh; ++y) {  // zero outside the mask (no temporary mask image)
    const uchar* mr = mask_roi.ptr<uchar>(y);
    float* ir = interior.ptr<float>(y);
    for (int x = 0; x < bw; ++x)
      if (!mr[x]) ir[x] = 0.f;
  }
  for (int pass = 0; pass <= p_.refine; ++pass) {
    if (pass > 0) m.conf.copyTo(interior);  // refinement: the confidence map is the new image
    m.runPass(mask_roi);
  }
  if (p_.smooth > 0) m.smoothField(mask_roi, p_.smooth);
  m.angle.copyTo(out.angle(box));
  m.conf.copyTo(out.confidence(box));
}

void OrientationFilter::Impl::smoothField(const cv::Mat& mask_roi, double sigma) {
  // Confidence-weighted mean of the doubled-angle vectors w (cos 2t, sin 2t) (theta ~ theta + pi),
  // zero outside the mask so that the outside never leaks in. OpenCV's vectorised polar maths.
  cv::multiply(angle, 2.0, v_angle);
  cv::polarToCart(conf, v_angle, vc, vs);
  cv::GaussianBlur(vc, vc, cv::Size(0, 0), sigma, sigma, cv::BORDER_CONSTANT);
  cv::GaussianBlur(vs, vs, cv::Size(0, 0), sigma, sigma, cv::BORDER_CONSTANT);
  cv::cartToPolar(vc, vs, v_mag, v_angle);  // angle in [0, 2 pi)
  const float pi = float(M_PI);
  for (int y = 0; y < angle.rows; ++y) {
    const uchar* mr = mask_roi.ptr<uchar>(y);
    const float* d = v_angle.ptr<float>(y);
    const float* g = v_mag.ptr<float>(y);
    float* a = angle.ptr<float>(y);
    float* w = conf.ptr<float>(y);
    for (int x = 0; x < angle.cols; ++x) {
      float t = 0.5f * d[x];
      t = t >= pi ? t - pi : t;
      a[x] = mr[x] ? t : 0.f;
      w[x] = mr[x] ? g[x] : 0.f;
    }
  }
}

OrientMap OrientationFilter::compute(const cv::Mat& grey, const cv::Mat& mask) {
  OrientMap out;
  compute(grey, mask, out);
  return out;
}

OrientMap computeOrientMap(const cv::Mat& grey, const cv::Mat& mask, const Orient2dParams& p) {
  OrientationFilter f(p);
  return f.compute(grey, mask);
}

}  // namespace hairgraph
