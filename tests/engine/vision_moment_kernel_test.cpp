// The moment kernel (eq. 9) against a brute-force reference: the dense kernel exactly, the sparse one
// on its grid points, at every thread count; and against values worked out by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

#include "engine/error.h"
#include "engine/vision/moment_image.h"

namespace selfloc {
namespace {

struct TestImage {
  std::vector<std::uint8_t> pixels;
  ImageView8 view;
};

// Random values in [lo, hi]; rows padded by `extra` bytes that hold garbage, so a kernel reading past
// the row end would change its result.
TestImage randomImage(int w, int h, int channels, unsigned seed, int lo = 0, int hi = 255, int extra = 5) {
  TestImage t;
  const std::ptrdiff_t stride = static_cast<std::ptrdiff_t>(w) * channels + extra;
  t.pixels.resize(static_cast<std::size_t>(stride) * h);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> d(lo, hi);
  for (auto& p : t.pixels) p = static_cast<std::uint8_t>(d(rng));
  t.view = {t.pixels.data(), w, h, channels, stride};
  return t;
}

void expectIdentical(const MomentImage& a, const MomentImage& b, const char* what) {
  ASSERT_EQ(a.width, b.width) << what;
  ASSERT_EQ(a.height, b.height) << what;
  ASSERT_EQ(a.channels, b.channels) << what;
  ASSERT_EQ(a.mean.size(), b.mean.size()) << what;
  std::size_t bad = 0;
  for (std::size_t i = 0; i < a.mean.size(); ++i)
    if (std::memcmp(&a.mean[i], &b.mean[i], sizeof(float)) != 0 ||
        std::memcmp(&a.moment4[i], &b.moment4[i], sizeof(float)) != 0) {
      if (bad++ < 3)
        ADD_FAILURE() << what << ": element " << i << " mean " << a.mean[i] << " vs " << b.mean[i] << ", m4 "
                      << a.moment4[i] << " vs " << b.moment4[i];
    }
  EXPECT_EQ(bad, 0u) << what;
}

TEST(MomentKernel, DenseEqualsReferenceExactly) {
  struct Case {
    int w, h, channels, window;
  };
  const Case cases[] = {{37, 29, 3, 7}, {64, 50, 3, 3},  {23, 61, 1, 15}, {5, 4, 3, 7},
                        {1, 1, 3, 7},   {1, 9, 2, 5},    {40, 3, 4, 11},  {17, 17, 3, 1},
                        {120, 97, 3, 9}, {31, 48, 3, 13}};
  unsigned seed = 1;
  for (const Case& c : cases) {
    const TestImage img = randomImage(c.w, c.h, c.channels, seed++);
    MomentKernel kernel({c.window, 4, 1});
    MomentImage out;
    kernel.dense(img.view, out);
    expectIdentical(out, momentImageReference(img.view, c.window),
                    ("dense " + std::to_string(c.w) + "x" + std::to_string(c.h) + " window " +
                     std::to_string(c.window))
                        .c_str());
  }
}

// The extremes: 0/255 checkerboards give the largest moments and the largest intermediate sums.
TEST(MomentKernel, DenseEqualsReferenceOnExtremeValues) {
  for (int window : {7, 15}) {
    TestImage img = randomImage(48, 40, 3, 99, 0, 1, 0);
    for (auto& p : img.pixels) p = p ? 255 : 0;
    MomentKernel kernel({window, 4, 2});
    MomentImage out;
    kernel.dense(img.view, out);
    expectIdentical(out, momentImageReference(img.view, window), "extreme values");
  }
}

TEST(MomentKernel, KnownValues) {
  // A constant image: mean = the value, moment 0 everywhere.
  std::vector<std::uint8_t> flat(30 * 20 * 3, 77);
  const ImageView8 fv{flat.data(), 30, 20, 3, 90};
  MomentKernel kernel;
  MomentImage out;
  kernel.dense(fv, out);
  for (std::size_t i = 0; i < out.mean.size(); ++i) {
    ASSERT_FLOAT_EQ(out.mean[i], 77.0f);
    ASSERT_EQ(out.moment4[i], 0.0f);
  }
  // Vertical stripes 0 / 200 of width 1, window 3, one channel: an interior window holds 6 of one
  // value and 3 of the other: mean m = 200/3 or 400/3, m4 = (6 (a - m)^4 + 3 (b - m)^4) / 9.
  std::vector<std::uint8_t> stripes(9 * 9);
  for (int v = 0; v < 9; ++v)
    for (int u = 0; u < 9; ++u) stripes[v * 9 + u] = (u % 2) ? 200 : 0;
  MomentKernel k3({3, 4, 1});
  k3.dense({stripes.data(), 9, 9, 1, 9}, out);
  for (int u = 1; u < 8; ++u) {
    const double a = (u % 2) ? 200.0 : 0.0, b = 200.0 - a;  // centre column value, its neighbours
    const double m = (3 * a + 6 * b) / 9;
    const double m4 = (3 * std::pow(a - m, 4) + 6 * std::pow(b - m, 4)) / 9;
    EXPECT_NEAR(out.mean[out.index(u, 4)], m, 1e-4);
    EXPECT_NEAR(out.moment4[out.index(u, 4)], m4, m4 * 1e-6);
  }
  // The top-left corner's window is clipped to 2 x 2 pixels: columns 0 (0) and 1 (200).
  EXPECT_FLOAT_EQ(out.mean[out.index(0, 0)], 100.0f);
  EXPECT_FLOAT_EQ(out.moment4[out.index(0, 0)], 1e8f);
}

TEST(MomentKernel, SparseEqualsDenseOnGridPoints) {
  struct Case {
    int w, h, window, step;
  };
  const Case cases[] = {{77, 58, 7, 4}, {64, 64, 7, 8}, {30, 21, 5, 3}, {9, 7, 7, 16}, {1, 6, 3, 2}, {50, 40, 15, 1}};
  unsigned seed = 50;
  for (const Case& c : cases) {
    const TestImage img = randomImage(c.w, c.h, 3, seed++);
    MomentKernel kernel({c.window, c.step, 1});
    MomentImage dense, sparse;
    kernel.dense(img.view, dense);
    kernel.sparse(img.view, sparse);
    const auto gu = MomentKernel::gridCoordinates(c.w, c.step), gv = MomentKernel::gridCoordinates(c.h, c.step);
    for (int v : gv)
      for (int u : gu)
        for (int ch = 0; ch < 3; ++ch) {
          ASSERT_EQ(sparse.mean[sparse.index(u, v, ch)], dense.mean[dense.index(u, v, ch)]) << u << "," << v;
          ASSERT_EQ(sparse.moment4[sparse.index(u, v, ch)], dense.moment4[dense.index(u, v, ch)]) << u << "," << v;
        }
    // Between grid points: bilinear, so within the range of the four surrounding grid values.
    for (std::size_t jv = 0; jv + 1 < gv.size(); ++jv)
      for (std::size_t ju = 0; ju + 1 < gu.size(); ++ju)
        for (int v = gv[jv]; v <= gv[jv + 1]; ++v)
          for (int u = gu[ju]; u <= gu[ju + 1]; ++u) {
            float lo = 1e30f, hi = -1e30f;
            for (int y : {gv[jv], gv[jv + 1]})
              for (int x : {gu[ju], gu[ju + 1]}) {
                lo = std::min(lo, dense.mean[dense.index(x, y)]);
                hi = std::max(hi, dense.mean[dense.index(x, y)]);
              }
            const float m = sparse.mean[sparse.index(u, v)];
            ASSERT_GE(m, lo - 1e-3f);
            ASSERT_LE(m, hi + 1e-3f);
          }
  }
  // step 1: the sparse kernel is the dense one.
  const TestImage img = randomImage(33, 26, 3, 7);
  MomentKernel kernel({7, 1, 1});
  MomentImage dense, sparse;
  kernel.dense(img.view, dense);
  kernel.sparse(img.view, sparse);
  expectIdentical(dense, sparse, "sparse with step 1");
}

// Off the grid, the sparse kernel is the bilinear interpolation of the dense kernel's grid values,
// computed here independently (along the grid rows first, then between them), value for value. Sizes
// and steps whose grid rows fall in several of the kernel's chunks, the last interval shorter.
TEST(MomentKernel, SparseIsBilinearBetweenDenseGridValues) {
  struct Case {
    int w, h, window, step, threads;
  };
  const Case cases[] = {{101, 139, 7, 4, 1}, {64, 97, 5, 5, 3}, {37, 200, 3, 2, 2}, {23, 1, 7, 4, 1}, {1, 29, 7, 3, 1}};
  unsigned seed = 90;
  for (const Case& c : cases) {
    const TestImage img = randomImage(c.w, c.h, 3, seed++);
    MomentImage dense, sparse;
    MomentKernel({c.window, 1, 1}).dense(img.view, dense);
    MomentKernel({c.window, c.step, c.threads}).sparse(img.view, sparse);
    const auto gu = MomentKernel::gridCoordinates(c.w, c.step), gv = MomentKernel::gridCoordinates(c.h, c.step);
    // Which interval a coordinate lies in, and its weight there (the last coordinate: the end of the
    // last interval).
    auto locate = [](const std::vector<int>& g, int x, std::size_t& j, float& t) {
      j = 0;
      while (j + 2 < g.size() && g[j + 1] <= x) ++j;
      t = g[j + 1] > g[j] ? static_cast<float>(x - g[j]) / static_cast<float>(g[j + 1] - g[j]) : 0.0f;
    };
    for (const bool m4 : {false, true}) {
      const std::vector<float>& d = m4 ? dense.moment4 : dense.mean;
      const std::vector<float>& s = m4 ? sparse.moment4 : sparse.mean;
      for (int v = 0; v < c.h; ++v)
        for (int u = 0; u < c.w; ++u)
          for (int ch = 0; ch < 3; ++ch) {
            std::size_t ju = 0, jv = 0;
            float tu = 0, tv = 0;
            locate(gu, u, ju, tu);
            locate(gv, v, jv, tv);
            auto along = [&](int y) {  // the grid row y interpolated at column u
              return d[dense.index(gu[ju], y, ch)] * (1.0f - tu) + d[dense.index(gu[ju + 1], y, ch)] * tu;
            };
            const float a = along(gv[jv]), b = along(gv[jv + 1]);
            // The last row is the last grid row itself; elsewhere the blend (t = 0 on a grid row).
            const float expect = (v == c.h - 1) ? b : a * (1.0f - tv) + b * tv;
            ASSERT_EQ(s[sparse.index(u, v, ch)], expect)
                << (m4 ? "m4" : "mean") << " at " << u << "," << v << " case " << c.w << "x" << c.h;
          }
    }
  }
}

TEST(MomentKernel, IdenticalAtEveryThreadCount) {
  const TestImage img = randomImage(211, 307, 3, 11);
  MomentImage dense1, sparse1;
  MomentKernel one({7, 4, 1});
  one.dense(img.view, dense1);
  one.sparse(img.view, sparse1);
  for (int threads : {2, 3, 8}) {
    MomentKernel k({7, 4, threads});
    MomentImage d, s;
    k.dense(img.view, d);
    k.sparse(img.view, s);
    expectIdentical(d, dense1, ("dense threads " + std::to_string(threads)).c_str());
    expectIdentical(s, sparse1, ("sparse threads " + std::to_string(threads)).c_str());
  }
}

TEST(MomentKernel, ReusedAcrossFramesAndSizes) {
  MomentKernel k({7, 4, 2});
  MomentImage out;
  for (unsigned seed : {1u, 2u, 3u}) {
    const int w = 40 + 10 * static_cast<int>(seed), h = 30 + 7 * static_cast<int>(seed);
    const TestImage img = randomImage(w, h, 3, seed);
    k.sparse(img.view, out);  // workspace shaped for the sparse grid first
    MomentImage fresh;
    MomentKernel({7, 4, 1}).sparse(img.view, fresh);
    expectIdentical(out, fresh, "sparse reused");
    k.dense(img.view, out);
    expectIdentical(out, momentImageReference(img.view, 7), "dense reused");
  }
}

TEST(MomentKernel, BadInput) {
  EXPECT_THROW(MomentKernel({6, 4, 1}), InvalidArgument);
  EXPECT_THROW(MomentKernel({17, 4, 1}), InvalidArgument);
  EXPECT_THROW(MomentKernel({7, 0, 1}), InvalidArgument);
  EXPECT_THROW(MomentKernel({7, 4, -1}), InvalidArgument);
  MomentKernel k;
  MomentImage out;
  std::vector<std::uint8_t> px(100);
  EXPECT_THROW(k.dense({nullptr, 5, 5, 3, 15}, out), InvalidArgument);
  EXPECT_THROW(k.dense({px.data(), 0, 5, 3, 15}, out), InvalidArgument);
  EXPECT_THROW(k.dense({px.data(), 5, 5, 3, 14}, out), InvalidArgument);
  EXPECT_THROW(k.sparse({px.data(), 5, 5, 5, 25}, out), InvalidArgument);
}

}  // namespace
}  // namespace selfloc
