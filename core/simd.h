// DIMKIT_SIMD_CLONES: compile a hot loop twice, for AVX2 and for baseline x86-64, and pick one
// at load time (GCC / Clang function multi-versioning). The binaries stay portable to any
// x86-64 machine while the cores that have AVX2 use it; elsewhere the macro is empty.
#pragma once

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && \
    !defined(DIMKIT_NO_SIMD_CLONES)
#define DIMKIT_SIMD_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define DIMKIT_SIMD_CLONES
#endif
