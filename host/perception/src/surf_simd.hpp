#pragma once

// Run-time choice of the SURF kernels. The build targets baseline x86-64, so the 8-wide kernels
// are compiled for AVX2 function by function (target attributes, not a -mavx2 translation unit:
// inline functions of shared headers compiled for AVX2 could otherwise be the copy the linker
// keeps) and chosen at run time. __m256i crosses no function boundary between code compiled for
// different targets (that would change the ABI): the helpers below are always inlined into an
// AVX2 function.
#if defined(__GNUC__) && defined(__x86_64__)
#define RELAY_SURF_AVX2 1
#include <immintrin.h>
#endif

namespace relay::perception::detail {

// Whether the AVX2 kernels run: the CPU has AVX2 and cv::useOptimized() is on
// (cv::setUseOptimized(false) turns them off as it does OpenCV's own dispatched code; the tests
// compare both paths). Always false without RELAY_SURF_AVX2.
bool have_avx2();

#ifdef RELAY_SURF_AVX2
__attribute__((target("avx2"), always_inline)) inline __m256i load8(const int* p) {
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
}

// Eight elements kStep apart from p, in the lane order of unpermute_avx2<kStep>: gathering each
// 4-lane half through shuffles leaves the samples permuted, and the same permutation for every
// box, so it is undone once per result instead of once per corner.
template <int kStep>
__attribute__((target("avx2"), always_inline)) inline __m256i load8_every(const int* p) {
  if constexpr (kStep == 1) {
    return load8(p);
  } else if constexpr (kStep == 2) {
    // Per 128-bit half: p0 p2 p8 p10 | p4 p6 p12 p14, i.e. samples 0 1 4 5 | 2 3 6 7.
    return _mm256_castps_si256(_mm256_shuffle_ps(
        _mm256_castsi256_ps(load8(p)), _mm256_castsi256_ps(load8(p + 8)), _MM_SHUFFLE(2, 0, 2, 0)));
  } else if constexpr (kStep == 4) {
    // p0 p8 p16 p24 | p4 p12 p20 p28, i.e. samples 0 2 4 6 | 1 3 5 7.
    const __m256i ab = _mm256_unpacklo_epi32(load8(p), load8(p + 8));
    const __m256i cd = _mm256_unpacklo_epi32(load8(p + 16), load8(p + 24));
    return _mm256_unpacklo_epi64(ab, cd);
  } else {
    static_assert(kStep == 8);
    return _mm256_i32gather_epi32(p, _mm256_setr_epi32(0, 8, 16, 24, 32, 40, 48, 56), 4);
  }
}

template <int kStep>
__attribute__((target("avx2"), always_inline)) inline __m256 unpermute_avx2(__m256 v) {
  if constexpr (kStep == 2) {
    return _mm256_castpd_ps(_mm256_permute4x64_pd(_mm256_castps_pd(v), _MM_SHUFFLE(3, 1, 2, 0)));
  } else if constexpr (kStep == 4) {
    return _mm256_permutevar8x32_ps(v, _mm256_setr_epi32(0, 4, 1, 5, 2, 6, 3, 7));
  } else {
    return v;
  }
}
#endif

}  // namespace relay::perception::detail
