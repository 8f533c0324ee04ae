#pragma once
/* internal: the run-time choice of vectorised paths (the build stays baseline x86-64). */

#if defined(__x86_64__) && defined(__GNUC__)
#define SATI_HAVE_AVX2 1
#endif

namespace sati::perception::internal {

#if defined(SATI_HAVE_AVX2)
/* Whether this CPU runs AVX2 code (functions compiled with target("avx2")). */
inline bool CpuHasAvx2() {
  static const bool has = __builtin_cpu_supports("avx2");
  return has;
}

/* Whether this CPU runs the AVX-512 code (target("avx512f,avx512vl,avx512dq")). */
inline bool CpuHasAvx512() {
  static const bool has = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
                          __builtin_cpu_supports("avx512dq");
  return has;
}
#endif

}  // namespace sati::perception::internal
