#include "robot/cli/bench_limits.h"

#include <algorithm>
#include <chrono>
#include <memory>
#include <thread>
#include <utility>
#include <vector>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace selfloc::bench {

namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Runs f(part) for part = 0..parts-1 at once, one part a thread (the calling thread takes part 0):
// plain threads rather than TBB tasks, so that `parts` threads really work at the same time.
template <class F>
void onEachThread(int parts, F&& f) {
  std::vector<std::thread> others;
  for (int p = 1; p < parts; ++p) others.emplace_back([&f, p] { f(p); });
  f(0);
  for (auto& t : others) t.join();
}

constexpr int kChains = 12;  // independent accumulators: FMA latency (4-5 cycles) x 2 units, and some

#if defined(__x86_64__)
__attribute__((target("avx2,fma"))) double fmaChainsAvx2(long iterations) {
  __m256d acc[kChains];
  for (int k = 0; k < kChains; ++k) acc[k] = _mm256_set1_pd(1.0 + 0.01 * k);
  const __m256d m = _mm256_set1_pd(0.999999), c = _mm256_set1_pd(1e-7);
  for (long i = 0; i < iterations; ++i)
    for (int k = 0; k < kChains; ++k) acc[k] = _mm256_fmadd_pd(acc[k], m, c);
  __m256d s = acc[0];
  for (int k = 1; k < kChains; ++k) s = _mm256_add_pd(s, acc[k]);
  alignas(32) double out[4];
  _mm256_store_pd(out, s);
  return out[0] + out[1] + out[2] + out[3];
}

double fmaChainsSse2(long iterations) {
  __m128d acc[kChains][2];
  for (int k = 0; k < kChains; ++k) acc[k][0] = acc[k][1] = _mm_set1_pd(1.0 + 0.01 * k);
  const __m128d m = _mm_set1_pd(0.999999), c = _mm_set1_pd(1e-7);
  for (long i = 0; i < iterations; ++i)
    for (int k = 0; k < kChains; ++k)
      for (int h = 0; h < 2; ++h) acc[k][h] = _mm_add_pd(_mm_mul_pd(acc[k][h], m), c);
  __m128d s = _mm_setzero_pd();
  for (int k = 0; k < kChains; ++k) s = _mm_add_pd(s, _mm_add_pd(acc[k][0], acc[k][1]));
  alignas(16) double out[2];
  _mm_store_pd(out, s);
  return out[0] + out[1];
}

bool hasAvx2Fma() { return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"); }
#else
double fmaChainsSse2(long iterations) {
  double acc[kChains][4];
  for (int k = 0; k < kChains; ++k)
    for (double& a : acc[k]) a = 1.0 + 0.01 * k;
  for (long i = 0; i < iterations; ++i)
    for (int k = 0; k < kChains; ++k)
      for (double& a : acc[k]) a = a * 0.999999 + 1e-7;
  double s = 0;
  for (int k = 0; k < kChains; ++k)
    for (double a : acc[k]) s += a;
  return s;
}
bool hasAvx2Fma() { return false; }
#endif

double fmaChains(long iterations) {
#if defined(__x86_64__)
  if (hasAvx2Fma()) return fmaChainsAvx2(iterations);
#endif
  return fmaChainsSse2(iterations);
}

}  // namespace

std::string fmaIsa() { return hasAvx2Fma() ? "avx2+fma" : "sse2"; }

double measureTriadGbps(int threads, std::size_t total_bytes, int reps) {
  const std::size_t n = std::max<std::size_t>(1024, total_bytes / (3 * sizeof(double)));
  // Not std::vector: its value-initialization would touch every page from this thread.
  std::unique_ptr<double[]> a(new double[n]), b(new double[n]), c(new double[n]);
  auto part = [&](int p) { return std::pair<std::size_t, std::size_t>(n * p / threads, n * (p + 1) / threads); };
  onEachThread(threads, [&](int p) {
    const auto [lo, hi] = part(p);
    for (std::size_t i = lo; i < hi; ++i) a[i] = 0.0, b[i] = 1.0, c[i] = 2.0;
  });
  const double s = 3.0;
  double best = 0;
  for (int r = 0; r < reps + 1; ++r) {  // the first pass warms up
    const auto t0 = std::chrono::steady_clock::now();
    onEachThread(threads, [&](int p) {
      const auto [lo, hi] = part(p);
      double* __restrict pa = a.get();
      const double* __restrict pb = b.get();
      const double* __restrict pc = c.get();
      for (std::size_t i = lo; i < hi; ++i) pa[i] = pb[i] + s * pc[i];
    });
    const double sec = secondsSince(t0);
    if (r > 0) best = std::max(best, 24.0 * static_cast<double>(n) / sec / 1e9);
  }
  volatile double sink = a[n / 2];
  (void)sink;
  return best;
}

double measureFmaGflops(int threads, double gflop_per_thread, int reps) {
  const double flops_per_iteration = 2.0 * 4 * kChains;
  const long iterations = std::max(1L, static_cast<long>(gflop_per_thread * 1e9 / flops_per_iteration));
  std::vector<double> out(static_cast<std::size_t>(threads));
  double best = 0;
  for (int r = 0; r < reps; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    onEachThread(threads, [&](int p) { out[static_cast<std::size_t>(p)] = fmaChains(iterations); });
    const double sec = secondsSince(t0);
    best = std::max(best, flops_per_iteration * static_cast<double>(iterations) * threads / sec / 1e9);
  }
  volatile double sink = out[0];
  (void)sink;
  return best;
}

}  // namespace selfloc::bench
