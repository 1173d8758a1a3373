#pragma once
// SELFLOC_VECTOR_CLONES before a function with a hot loop: the function is compiled for the baseline and
// for AVX2 / AVX-512 machines, chosen at load time (GCC function multiversioning), so the build stays
// portable and the inner loops get the wide vectors. The clones do the same integer and IEEE operations
// (no contraction of a * b + c into one FMA, which the AVX2 clones would do otherwise and round
// differently), so every machine gives the same bits.
// Not under ThreadSanitizer: the clones' resolver runs during relocation, before TSan's runtime is up,
// and its instrumented code crashes the program at load. GCC only (elsewhere: the baseline build).
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__) && !defined(__SANITIZE_THREAD__)
#define SELFLOC_VECTOR_CLONES __attribute__((target_clones("default", "arch=x86-64-v3", "arch=x86-64-v4"), optimize("fp-contract=off")))
#else
#define SELFLOC_VECTOR_CLONES
#endif
