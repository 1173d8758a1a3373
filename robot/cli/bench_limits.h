#pragma once
// This machine's physical limits for P4, measured in the same run as the kernels: the memory bandwidth
// (a STREAM-like triad) and the arithmetic peak (independent FMA chains), each at a given number of
// threads working at once.
#include <cstddef>
#include <string>

namespace selfloc::bench {

// Triad a[i] = b[i] + s * c[i] over three arrays of `total_bytes` / 3 each, split in `threads` equal
// parts (first touch by the same split). Returns GB/s (1e9 bytes, 24 bytes an element as STREAM
// counts, write-allocate traffic not counted): the best of `reps` passes.
double measureTriadGbps(int threads, std::size_t total_bytes, int reps);

// `threads` threads each run `gflop_per_thread` GFLOP of independent fused multiply-adds on 4-wide
// doubles (AVX2+FMA where the CPU has them, else SSE2 multiply and add). Returns GFLOP/s, the best of
// `reps` runs.
double measureFmaGflops(int threads, double gflop_per_thread, int reps);
std::string fmaIsa();  // "avx2+fma" or "sse2"

}  // namespace selfloc::bench
