// Lanes of double for the batched fused right-hand side (FusedClosedLoop::fused_rhs_batch,
// src/sim/fused_closed_loop.md, "6. Several states at once"): D2, two lanes in one SSE2
// register (GCC's vector extensions, __attribute__((vector_size(16)))).  +, -, *, / and the
// comparisons act lane by lane with the IEEE rounding of the scalar operation, and an
// operation of a double with a vector is that operation in every lane: a lane computes
// exactly what the scalar code computes from the same operands in the same order.  sqrt is
// the vector instruction (correctly rounded, as std::sqrt); tanh and sincos are SLEEF's, in
// a scalar form with the lanes' bits (below).  D4, four lanes (vector_size(32)), is for the
// BIPEDMC_ISA = x86-64-v3 build, where it is one AVX register; with SSE2 it takes two registers
// per value and costs more than two D2 calls (results/performance.md, step 5), so the generic
// build does not use it.  D4's sqrt, tanh and sincos are D2's on its two halves or the same IEEE
// instruction, so a D4 lane is a D2 lane bit for bit when the code around them is not
// contracted (fused_closed_loop.md, section 6).  The code is templated on the vector type (Traits).
#pragma once

#include <cmath>
#include <cstring>

#include <immintrin.h>
#include <sleef.h>

namespace bipedmc::lanes {

typedef double D2 __attribute__((vector_size(16)));    ///< two doubles
typedef long long M2 __attribute__((vector_size(16))); ///< a comparison's lanes: -1 true, 0 false
typedef double D4 __attribute__((vector_size(32)));    ///< four doubles
typedef long long M4 __attribute__((vector_size(32))); ///< D4's comparison lanes

/// Lanes and mask type of a vector type.
template <class V> struct Traits;
template <> struct Traits<D2> {
  static constexpr int kLanes = 2;
  using Mask = M2;
};
template <> struct Traits<D4> {
  static constexpr int kLanes = 4;
  using Mask = M4;
};
template <class V> using Mask = typename Traits<V>::Mask;

inline constexpr long long kNoSign = 0x7fffffffffffffffLL; ///< every bit but the sign

/// Every lane v.
template <class V> inline V splat(double v) {
  V r;
  for (int i = 0; i < Traits<V>::kLanes; ++i)
    r[i] = v;
  return r;
}
/// The lanes v[0], .., v[kLanes - 1].
template <class V> inline V load(const double* v) {
  V r;
  std::memcpy(&r, v, sizeof r);
  return r;
}
template <class V> inline Mask<V> all_true() {
  return Mask<V>{} == Mask<V>{};
}

/// m ? a : b lane by lane.
template <class V> inline V select(Mask<V> m, V a, V b) {
  return m ? a : b;
}

/// std::max(a, b) = (a < b) ? b : a lane by lane (the same choice for NaN and signed zeros).
template <class V> inline V max(V a, V b) {
  return select<V>(a < b, b, a);
}

/// |x|: the sign bit cleared, as std::abs does.
template <class V> inline V abs(V x) {
  return (V)((Mask<V>)x & kNoSign);
}

/// The vector square root (IEEE, correctly rounded: std::sqrt's value).
inline D2 sqrt(D2 x) {
  return _mm_sqrt_pd(x);
}

// Without AVX (the generic build, whose fused code does not use D4: tests only) GCC warns that a
// 32-byte vector is passed in memory, an ABI note that does not concern inline functions.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"

/// D4's lanes 0, 1 and 2, 3 as pairs, and back.
inline D2 low(D4 x) {
  return D2{x[0], x[1]};
}
inline D2 high(D4 x) {
  return D2{x[2], x[3]};
}
inline D4 join(D2 lo, D2 hi) {
  return D4{lo[0], lo[1], hi[0], hi[1]};
}

/// The vector square root of four lanes (IEEE, correctly rounded like D2's).
inline D4 sqrt(D4 x) {
#if defined(__AVX__)
  return _mm256_sqrt_pd(x);
#else
  return join(sqrt(low(x)), sqrt(high(x)));
#endif
}

// tanh and sincos from SLEEF (libsleef-dev, https://sleef.org), its SSE2 variants with a
// 3.5-ulp error bound: fixed code paths (not SLEEF's dispatchers, which pick an instruction set
// at run time), so every lane is the same function of its operand on every x86-64 machine and
// whatever the glibc.  The scalar forms put the operand in both lanes and keep lane 0: the
// scalar fused code and the lanes compute the same bits.  2.4 and 4.2 times cheaper than
// libm's tanh and sin + cos (results/performance.md, step 7), which the reference model code
// keeps.

/// tanh lane by lane (SLEEF's Sleef_tanhd2_u35sse2).
inline D2 tanh(D2 x) {
  return Sleef_tanhd2_u35sse2(x);
}
inline double tanh(double x) {
  return _mm_cvtsd_f64(Sleef_tanhd2_u35sse2(_mm_set1_pd(x)));
}
/// sin and cos lane by lane (SLEEF's Sleef_sincosd2_u35sse2).
inline void sincos(D2 x, D2& s, D2& c) {
  const Sleef___m128d_2 r = Sleef_sincosd2_u35sse2(x);
  s = r.x;
  c = r.y;
}
inline void sincos(double x, double& s, double& c) {
  const Sleef___m128d_2 r = Sleef_sincosd2_u35sse2(_mm_set1_pd(x));
  s = _mm_cvtsd_f64(r.x);
  c = _mm_cvtsd_f64(r.y);
}

/// D4's tanh and sincos: D2's on each half, the same bits as D2 lanes and as the scalar forms
/// (SLEEF's AVX2 variants are other functions, with other roundings).
inline D4 tanh(D4 x) {
  return join(tanh(low(x)), tanh(high(x)));
}
inline void sincos(D4 x, D4& s, D4& c) {
  D2 s0, c0, s1, c1;
  sincos(low(x), s0, c0);
  sincos(high(x), s1, c1);
  s = join(s0, s1);
  c = join(c0, c1);
}

#pragma GCC diagnostic pop

/// Lanes where x is finite: x - x is 0 there and NaN for an infinity or a NaN.
template <class V> inline Mask<V> finite(V x) {
  return (x - x) == 0.0;
}

} // namespace bipedmc::lanes
