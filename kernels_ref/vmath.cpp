#include "kernels_ref/vmath.hpp"

#include <cmath>

#if defined(__x86_64__) && defined(__GLIBC__) && (__GLIBC__ > 2 || __GLIBC_MINOR__ >= 35)
#include <immintrin.h>
#define RATBODY_LIBMVEC 1
// glibc's vector math ABI names: b = SSE (2 doubles), d = AVX2 (4 doubles).
extern "C" __m128d _ZGVbN2v_exp(__m128d);
extern "C" __m128d _ZGVbN2v_tanh(__m128d);
extern "C" __m256d _ZGVdN4v_exp(__m256d);
extern "C" __m256d _ZGVdN4v_tanh(__m256d);
extern "C" __m128 _ZGVbN4v_expf(__m128);
extern "C" __m256 _ZGVdN8v_expf(__m256);
#endif

namespace ratbody::ref {
namespace {

#ifdef RATBODY_LIBMVEC
template <__m128d (*F)(__m128d)>
size_t run2(const double* x, double* y, size_t n) {
  size_t i = 0;
  for (; i + 2 <= n; i += 2) _mm_storeu_pd(y + i, F(_mm_loadu_pd(x + i)));
  return i;
}

template <__m256d (*F)(__m256d)>
__attribute__((target("avx2"))) size_t run4(const double* x, double* y, size_t n) {
  size_t i = 0;
  for (; i + 4 <= n; i += 4) _mm256_storeu_pd(y + i, F(_mm256_loadu_pd(x + i)));
  return i;
}

size_t run4f(const float* x, float* y, size_t n) {
  size_t i = 0;
  for (; i + 4 <= n; i += 4) _mm_storeu_ps(y + i, _ZGVbN4v_expf(_mm_loadu_ps(x + i)));
  return i;
}

__attribute__((target("avx2"))) size_t run8f(const float* x, float* y, size_t n) {
  size_t i = 0;
  for (; i + 8 <= n; i += 8) _mm256_storeu_ps(y + i, _ZGVdN8v_expf(_mm256_loadu_ps(x + i)));
  return i;
}

const bool avx2 = __builtin_cpu_supports("avx2");
#endif

}  // namespace

void exp_n(const double* x, double* y, size_t n) {
  size_t i = 0;
#ifdef RATBODY_LIBMVEC
  i = avx2 ? run4<_ZGVdN4v_exp>(x, y, n) : run2<_ZGVbN2v_exp>(x, y, n);
#endif
  for (; i < n; ++i) y[i] = std::exp(x[i]);
}

void exp_n(const float* x, float* y, size_t n) {
  size_t i = 0;
#ifdef RATBODY_LIBMVEC
  i = avx2 ? run8f(x, y, n) : run4f(x, y, n);
#endif
  for (; i < n; ++i) y[i] = std::exp(x[i]);
}

void tanh_n(const double* x, double* y, size_t n) {
  size_t i = 0;
#ifdef RATBODY_LIBMVEC
  i = avx2 ? run4<_ZGVdN4v_tanh>(x, y, n) : run2<_ZGVbN2v_tanh>(x, y, n);
#endif
  for (; i < n; ++i) y[i] = std::tanh(x[i]);
}

}  // namespace ratbody::ref
