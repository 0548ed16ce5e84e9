// The AVX2 marching kernel of brick casting: the eight rays of a RayPacket advance together, one
// sample per step, each lane masked off when its range ends or its alpha reaches 1. It computes
// what marchPacketPortable computes (cast_brick.cpp), with fused multiply-adds, gathers for the
// voxels, and the transfer function's segments looked up in registers when there are at most 8.
// Compiled for AVX2 + FMA through a target attribute; castBrickRows calls it only when the CPU
// has both, and then for every pixel of the frame, so bricking still changes no sample.
#include <limits>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

#include "passes/bricks/bricks_types.h"

namespace vf::detail {

#if defined(__x86_64__) && defined(__GNUC__)

#define VF_AVX2 __attribute__((target("avx2,fma")))

namespace {

VF_AVX2 inline __m256 clamp01(__m256 v) {
  return _mm256_min_ps(_mm256_max_ps(v, _mm256_setzero_ps()), _mm256_set1_ps(1.0f));
}

// correctedAlpha (cast_brick.cpp) on eight lanes; both branches computed and blended.
VF_AVX2 inline __m256 correctedAlpha8(__m256 a, __m256 e) {
  const __m256 one = _mm256_set1_ps(1.0f);
  const __m256 small = _mm256_cmp_ps(a, _mm256_set1_ps(0.25f), _CMP_LE_OQ);
  const __m256 zSmall =
      _mm256_div_ps(_mm256_sub_ps(_mm256_setzero_ps(), a), _mm256_sub_ps(_mm256_set1_ps(2.0f), a));
  // 1 - a = m 2^n with m in [1, 2) from the bits, then folded into [0.75, 1.5).
  const __m256i bits = _mm256_castps_si256(_mm256_sub_ps(one, a));
  __m256i n = _mm256_sub_epi32(_mm256_srli_epi32(bits, 23), _mm256_set1_epi32(127));
  __m256 m = _mm256_castsi256_ps(_mm256_or_si256(
      _mm256_and_si256(bits, _mm256_set1_epi32(0x7fffff)), _mm256_set1_epi32(0x3f800000)));
  const __m256 fold = _mm256_cmp_ps(m, _mm256_set1_ps(1.5f), _CMP_GT_OQ);
  m = _mm256_blendv_ps(m, _mm256_mul_ps(m, _mm256_set1_ps(0.5f)), fold);
  n = _mm256_sub_epi32(n, _mm256_castps_si256(fold));  // fold lanes are all ones: -(-1) = +1
  const __m256 zLarge = _mm256_div_ps(_mm256_sub_ps(m, one), _mm256_add_ps(m, one));
  const __m256 z = _mm256_blendv_ps(zLarge, zSmall, small);
  const __m256 nf = _mm256_blendv_ps(_mm256_cvtepi32_ps(n), _mm256_setzero_ps(), small);
  const __m256 z2 = _mm256_mul_ps(z, z);
  __m256 series = _mm256_fmadd_ps(z2, _mm256_set1_ps(1.0f / 9.0f), _mm256_set1_ps(1.0f / 7.0f));
  series = _mm256_fmadd_ps(z2, series, _mm256_set1_ps(1.0f / 5.0f));
  series = _mm256_fmadd_ps(z2, series, _mm256_set1_ps(1.0f / 3.0f));
  series = _mm256_fmadd_ps(z2, series, one);
  const __m256 log2x =
      _mm256_fmadd_ps(_mm256_mul_ps(_mm256_set1_ps(2.8853900817779268f), z), series, nf);
  const __m256 y = _mm256_max_ps(_mm256_mul_ps(e, log2x), _mm256_set1_ps(-126.0f));
  const __m256 j = _mm256_round_ps(y, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  const __m256 x = _mm256_mul_ps(_mm256_sub_ps(y, j), _mm256_set1_ps(0.69314718055994531f));
  __m256 q = _mm256_fmadd_ps(x, _mm256_set1_ps(1.0f / 5040.0f), _mm256_set1_ps(1.0f / 720.0f));
  q = _mm256_fmadd_ps(x, q, _mm256_set1_ps(1.0f / 120.0f));
  q = _mm256_fmadd_ps(x, q, _mm256_set1_ps(1.0f / 24.0f));
  q = _mm256_fmadd_ps(x, q, _mm256_set1_ps(1.0f / 6.0f));
  q = _mm256_fmadd_ps(x, q, _mm256_set1_ps(0.5f));
  q = _mm256_fmadd_ps(x, q, one);
  q = _mm256_mul_ps(x, q);
  const __m256i ji = _mm256_cvtps_epi32(j);
  const __m256 scale =
      _mm256_castsi256_ps(_mm256_slli_epi32(_mm256_add_epi32(ji, _mm256_set1_epi32(127)), 23));
  const __m256 general = _mm256_fnmadd_ps(_mm256_add_ps(one, q), scale, one);
  __m256 alpha = _mm256_blendv_ps(general, _mm256_sub_ps(_mm256_setzero_ps(), q),
                                  _mm256_cmp_ps(j, _mm256_setzero_ps(), _CMP_EQ_OQ));
  // Saturated: opacity 1, or 2^y below the float range (y clamped at -126).
  const __m256 saturated = _mm256_or_ps(_mm256_cmp_ps(a, one, _CMP_GE_OQ),
                                        _mm256_cmp_ps(y, _mm256_set1_ps(-126.0f), _CMP_LE_OQ));
  alpha = _mm256_blendv_ps(alpha, one, saturated);
  return alpha;
}

// Unmasked: the sampler clamps every lane's indices into the brick, finished lanes included.
// Front-to-back accumulation of four lanes in double.
struct Accum4 {
  __m256d r, g, b, a;

  VF_AVX2 void clear() { r = g = b = a = _mm256_setzero_pd(); }

  VF_AVX2 void add(__m128 alpha, __m128 cr, __m128 cg, __m128 cb) {
    const __m256d w = _mm256_mul_pd(_mm256_sub_pd(_mm256_set1_pd(1.0), a), _mm256_cvtps_pd(alpha));
    r = _mm256_fmadd_pd(w, _mm256_cvtps_pd(cr), r);
    g = _mm256_fmadd_pd(w, _mm256_cvtps_pd(cg), g);
    b = _mm256_fmadd_pd(w, _mm256_cvtps_pd(cb), b);
    a = _mm256_add_pd(a, w);
  }
  // All-ones in every 32-bit half of the lanes whose alpha is still below 1.
  VF_AVX2 __m256d open() const { return _mm256_cmp_pd(a, _mm256_set1_pd(1.0), _CMP_LT_OQ); }
  VF_AVX2 void store(float* pr, float* pg, float* pb, float* pa) const {
    _mm_storeu_ps(pr, _mm256_cvtpd_ps(r));
    _mm_storeu_ps(pg, _mm256_cvtpd_ps(g));
    _mm_storeu_ps(pb, _mm256_cvtpd_ps(b));
    _mm_storeu_ps(pa, _mm256_cvtpd_ps(a));
  }
};

VF_AVX2 inline __m256 gather(const float* base, __m256i index) {
  return _mm256_i32gather_ps(base, index, 4);
}

// The voxels at index and index + 1 of every lane, with half the gathered elements: two 64-bit
// gathers of (v[i], v[i + 1]) pairs, then de-interleaved. `shuffled` holds the lane indices in the
// order 0 1 4 5 2 3 6 7, which the de-interleaving shuffle puts back in order 0 .. 7.
VF_AVX2 inline void gatherPair(const float* base, __m256i shuffled, __m256& first, __m256& second) {
  const double* pairs = reinterpret_cast<const double*>(base);
  const __m256d all = _mm256_castsi256_pd(_mm256_set1_epi32(-1));
  const __m256 a = _mm256_castpd_ps(_mm256_mask_i32gather_pd(
      _mm256_setzero_pd(), pairs, _mm256_castsi256_si128(shuffled), all, 4));
  const __m256 b = _mm256_castpd_ps(_mm256_mask_i32gather_pd(
      _mm256_setzero_pd(), pairs, _mm256_extracti128_si256(shuffled, 1), all, 4));
  first = _mm256_shuffle_ps(a, b, _MM_SHUFFLE(2, 0, 2, 0));
  second = _mm256_shuffle_ps(a, b, _MM_SHUFFLE(3, 1, 3, 1));
}

}  // namespace

VF_AVX2 void marchPacketAvx2(const BrickSampler& smp, const FloatTransfer& tf, float exponent,
                             RayPacket& p) {
  const __m256 ubx = _mm256_load_ps(p.ubx), uby = _mm256_load_ps(p.uby),
               ubz = _mm256_load_ps(p.ubz);
  const __m256 dux = _mm256_load_ps(p.dux), duy = _mm256_load_ps(p.duy),
               duz = _mm256_load_ps(p.duz);
  __m256i k = _mm256_load_si256(reinterpret_cast<const __m256i*>(p.kBegin));
  const __m256i kEnd = _mm256_load_si256(reinterpret_cast<const __m256i*>(p.kEnd));
  const __m256i kLast = _mm256_load_si256(reinterpret_cast<const __m256i*>(p.kLast));
  const __m256 lastExponent = _mm256_load_ps(p.lastExponent);
  const __m256 fullExponent = _mm256_set1_ps(exponent);
  const bool unit = exponent == 1.0f;

  const __m256i lo[3] = {_mm256_set1_epi32(smp.lo[0]), _mm256_set1_epi32(smp.lo[1]),
                         _mm256_set1_epi32(smp.lo[2])};
  const __m256i lastBase[3] = {_mm256_set1_epi32(smp.lastBase[0]),
                               _mm256_set1_epi32(smp.lastBase[1]),
                               _mm256_set1_epi32(smp.lastBase[2])};
  const __m256i nx = _mm256_set1_epi32(smp.nx), nxy = _mm256_set1_epi32(smp.nxy);
  const __m256i sx = _mm256_set1_epi32(smp.sx), sy = _mm256_set1_epi32(smp.sy),
                sz = _mm256_set1_epi32(smp.sz), syz = _mm256_set1_epi32(smp.sy + smp.sz);
  // x neighbours are adjacent in memory unless the brick is one voxel thick along x.
  const bool pairs = smp.sx == 1;
  const __m256i pairOrder = _mm256_setr_epi32(0, 1, 4, 5, 2, 3, 6, 7);
  const __m256 zero = _mm256_setzero_ps();
  const __m256 maxFinite = _mm256_set1_ps(std::numeric_limits<float>::max());
  const __m256 absMask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));

  const __m256 tfLo = _mm256_set1_ps(tf.lo), tfHi = _mm256_set1_ps(tf.hi);
  const bool inRegisters = tf.segments <= FloatTransfer::kPermuteSegments;
  __m256 regStart = zero, regR = zero, regG = zero, regB = zero, regA = zero;
  __m256 regSR = zero, regSG = zero, regSB = zero, regSA = zero;
  __m256 inner[FloatTransfer::kPermuteSegments - 1];  // breakpoints between segments
  if (inRegisters) {
    for (int j = 1; j < tf.segments; ++j) {
      inner[j - 1] = _mm256_set1_ps(tf.starts[static_cast<std::size_t>(j)]);
    }
    regStart = _mm256_loadu_ps(tf.starts.data());
    regR = _mm256_loadu_ps(tf.baseR.data());
    regG = _mm256_loadu_ps(tf.baseG.data());
    regB = _mm256_loadu_ps(tf.baseB.data());
    regA = _mm256_loadu_ps(tf.baseA.data());
    regSR = _mm256_loadu_ps(tf.slopeR.data());
    regSG = _mm256_loadu_ps(tf.slopeG.data());
    regSB = _mm256_loadu_ps(tf.slopeB.data());
    regSA = _mm256_loadu_ps(tf.slopeA.data());
  }
  const __m256 binScale = _mm256_set1_ps(tf.binScale);
  const __m256i binLast = _mm256_set1_epi32(tf.binCount - 1);
  const __m256i segLast = _mm256_set1_epi32(tf.segments - 1);

  // Accumulated in double, lanes 0-3 and 4-7: a ray's hundreds of float additions would
  // otherwise round differently in a long chain (one brick) and in short ones (many bricks).
  Accum4 lo4, hi4;
  lo4.clear();
  hi4.clear();
  __m256 active = _mm256_castsi256_ps(_mm256_cmpgt_epi32(kEnd, k));
  std::int64_t taken = 0;
  for (int lanes = _mm256_movemask_ps(active); lanes != 0; lanes = _mm256_movemask_ps(active)) {
    taken += __builtin_popcount(static_cast<unsigned>(lanes));
    const __m256 kf = _mm256_cvtepi32_ps(k);
    const __m256 u[3] = {_mm256_fmadd_ps(kf, dux, ubx), _mm256_fmadd_ps(kf, duy, uby),
                         _mm256_fmadd_ps(kf, duz, ubz)};
    __m256i rel[3];
    __m256 f[3];
    for (int a = 0; a < 3; ++a) {
      __m256i i = _mm256_cvttps_epi32(u[a]);
      i = _mm256_min_epi32(_mm256_max_epi32(i, lo[a]), lastBase[a]);
      f[a] = clamp01(_mm256_sub_ps(u[a], _mm256_cvtepi32_ps(i)));
      rel[a] = _mm256_sub_epi32(i, lo[a]);
    }
    const __m256i i000 = _mm256_add_epi32(_mm256_add_epi32(rel[0], _mm256_mullo_epi32(rel[1], nx)),
                                          _mm256_mullo_epi32(rel[2], nxy));
    const __m256i i010 = _mm256_add_epi32(i000, sy);
    const __m256i i001 = _mm256_add_epi32(i000, sz);
    const __m256i i011 = _mm256_add_epi32(i001, sy);
    const float* v = smp.voxels;
    __m256 p000, p100, p010, p110, p001, p101, p011, p111;
    if (pairs) {
      const __m256i base = _mm256_permutevar8x32_epi32(i000, pairOrder);
      gatherPair(v, base, p000, p100);
      gatherPair(v, _mm256_add_epi32(base, sy), p010, p110);
      gatherPair(v, _mm256_add_epi32(base, sz), p001, p101);
      gatherPair(v, _mm256_add_epi32(base, syz), p011, p111);
    } else {
      p000 = gather(v, i000);
      p100 = gather(v, _mm256_add_epi32(i000, sx));
      p010 = gather(v, i010);
      p110 = gather(v, _mm256_add_epi32(i010, sx));
      p001 = gather(v, i001);
      p101 = gather(v, _mm256_add_epi32(i001, sx));
      p011 = gather(v, i011);
      p111 = gather(v, _mm256_add_epi32(i011, sx));
    }
    const __m256 c00 = _mm256_fmadd_ps(f[0], _mm256_sub_ps(p100, p000), p000);
    const __m256 c10 = _mm256_fmadd_ps(f[0], _mm256_sub_ps(p110, p010), p010);
    const __m256 c01 = _mm256_fmadd_ps(f[0], _mm256_sub_ps(p101, p001), p001);
    const __m256 c11 = _mm256_fmadd_ps(f[0], _mm256_sub_ps(p111, p011), p011);
    const __m256 c0 = _mm256_fmadd_ps(f[1], _mm256_sub_ps(c10, c00), c00);
    const __m256 c1 = _mm256_fmadd_ps(f[1], _mm256_sub_ps(c11, c01), c01);
    const __m256 s = _mm256_fmadd_ps(f[2], _mm256_sub_ps(c1, c0), c0);
    // Non-finite stencils sample transparent.
    const __m256 finite = _mm256_cmp_ps(_mm256_and_ps(s, absMask), maxFinite, _CMP_LE_OQ);
    const __m256 sc = _mm256_min_ps(_mm256_max_ps(s, tfLo), tfHi);

    __m256 start, r, g, b, alphaRaw;
    if (inRegisters) {
      // Segment = number of inner breakpoints at or below s.
      __m256i seg = _mm256_setzero_si256();
      for (int j = 0; j + 1 < tf.segments; ++j) {
        seg = _mm256_sub_epi32(seg, _mm256_castps_si256(_mm256_cmp_ps(sc, inner[j], _CMP_GE_OQ)));
      }
      start = _mm256_permutevar8x32_ps(regStart, seg);
      const __m256 ds = _mm256_sub_ps(sc, start);
      r = _mm256_fmadd_ps(ds, _mm256_permutevar8x32_ps(regSR, seg),
                          _mm256_permutevar8x32_ps(regR, seg));
      g = _mm256_fmadd_ps(ds, _mm256_permutevar8x32_ps(regSG, seg),
                          _mm256_permutevar8x32_ps(regG, seg));
      b = _mm256_fmadd_ps(ds, _mm256_permutevar8x32_ps(regSB, seg),
                          _mm256_permutevar8x32_ps(regB, seg));
      alphaRaw = _mm256_fmadd_ps(ds, _mm256_permutevar8x32_ps(regSA, seg),
                                 _mm256_permutevar8x32_ps(regA, seg));
    } else {
      __m256i bin = _mm256_cvttps_epi32(_mm256_mul_ps(_mm256_sub_ps(sc, tfLo), binScale));
      bin = _mm256_min_epi32(_mm256_max_epi32(bin, _mm256_setzero_si256()), binLast);
      __m256i seg = _mm256_i32gather_epi32(tf.bins.data(), bin, 4);
      const __m256i oneI = _mm256_set1_epi32(1);
      for (;;) {  // up while the next segment starts at or below s
        const __m256 next = _mm256_i32gather_ps(tf.starts.data(), _mm256_add_epi32(seg, oneI), 4);
        const __m256i up =
            _mm256_and_si256(_mm256_castps_si256(_mm256_cmp_ps(sc, next, _CMP_GE_OQ)),
                             _mm256_cmpgt_epi32(segLast, seg));
        if (_mm256_testz_si256(up, up)) break;
        seg = _mm256_sub_epi32(seg, up);
      }
      for (;;) {  // down while this segment starts above s
        const __m256 here = _mm256_i32gather_ps(tf.starts.data(), seg, 4);
        const __m256i down =
            _mm256_and_si256(_mm256_castps_si256(_mm256_cmp_ps(sc, here, _CMP_LT_OQ)),
                             _mm256_cmpgt_epi32(seg, _mm256_setzero_si256()));
        if (_mm256_testz_si256(down, down)) break;
        seg = _mm256_add_epi32(seg, down);
      }
      start = _mm256_i32gather_ps(tf.starts.data(), seg, 4);
      const __m256 ds = _mm256_sub_ps(sc, start);
      r = _mm256_fmadd_ps(ds, _mm256_i32gather_ps(tf.slopeR.data(), seg, 4),
                          _mm256_i32gather_ps(tf.baseR.data(), seg, 4));
      g = _mm256_fmadd_ps(ds, _mm256_i32gather_ps(tf.slopeG.data(), seg, 4),
                          _mm256_i32gather_ps(tf.baseG.data(), seg, 4));
      b = _mm256_fmadd_ps(ds, _mm256_i32gather_ps(tf.slopeB.data(), seg, 4),
                          _mm256_i32gather_ps(tf.baseB.data(), seg, 4));
      alphaRaw = _mm256_fmadd_ps(ds, _mm256_i32gather_ps(tf.slopeA.data(), seg, 4),
                                 _mm256_i32gather_ps(tf.baseA.data(), seg, 4));
    }
    const __m256 opacity = clamp01(alphaRaw);
    const __m256 last = _mm256_castsi256_ps(_mm256_cmpeq_epi32(k, kLast));
    const __m256 e = _mm256_blendv_ps(fullExponent, lastExponent, last);
    __m256 alpha = correctedAlpha8(opacity, e);
    if (unit) alpha = _mm256_blendv_ps(opacity, alpha, last);  // a full unit step: alpha = a
    const __m256 visible =
        _mm256_and_ps(_mm256_and_ps(active, finite), _mm256_cmp_ps(opacity, zero, _CMP_GT_OQ));
    const __m256 masked = _mm256_and_ps(alpha, visible);
    lo4.add(_mm256_castps256_ps128(masked), _mm256_castps256_ps128(r), _mm256_castps256_ps128(g),
            _mm256_castps256_ps128(b));
    hi4.add(_mm256_extractf128_ps(masked, 1), _mm256_extractf128_ps(r, 1),
            _mm256_extractf128_ps(g, 1), _mm256_extractf128_ps(b, 1));
    k = _mm256_add_epi32(k, _mm256_set1_epi32(1));
    // Lanes stop at their range's end, or once nothing more can show through.
    const __m256 open = _mm256_castpd_ps(_mm256_permute4x64_pd(
        _mm256_castps_pd(_mm256_shuffle_ps(_mm256_castpd_ps(lo4.open()),
                                           _mm256_castpd_ps(hi4.open()), _MM_SHUFFLE(2, 0, 2, 0))),
        _MM_SHUFFLE(3, 1, 2, 0)));
    active = _mm256_and_ps(_mm256_and_ps(active, _mm256_castsi256_ps(_mm256_cmpgt_epi32(kEnd, k))),
                           open);
  }
  p.taken = taken;
  lo4.store(p.r, p.g, p.b, p.a);
  hi4.store(p.r + 4, p.g + 4, p.b + 4, p.a + 4);
}

#undef VF_AVX2

#else

void marchPacketAvx2(const BrickSampler& sampler, const FloatTransfer& tf, float exponent,
                     RayPacket& packet) {
  marchPacketPortable(sampler, tf, exponent, packet);
}

#endif

}  // namespace vf::detail
