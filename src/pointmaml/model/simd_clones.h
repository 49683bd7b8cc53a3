#pragma once
// PM_SIMD_CLONES before a loop kernel: GCC compiles it for AVX-512, AVX2 and the baseline and picks
// one at load time by the CPU's features (target_clones; "arch=" clones would test the CPU model and
// take the baseline on AMD). Elsewhere it is the plain function.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define PM_SIMD_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define PM_SIMD_CLONES
#endif
