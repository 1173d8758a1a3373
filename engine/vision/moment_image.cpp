#include "engine/vision/moment_image.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include <algorithm>
#include <string>

#include "engine/error.h"
#include "engine/vision/vector_clones.h"

// The row kernels are compiled for the baseline, AVX2 and AVX-512 (engine/vision/vector_clones.h).

namespace selfloc {

namespace {

constexpr int kCentre = 128;  // values are centred on this before their powers are summed
constexpr int kBandRows = 48;  // rows per band of the dense kernel (a band re-sums window_px rows)

// The rounding every implementation shares: mean = S1 * (1 / N), m4 = Q * (1 / N^4) (multiplications,
// which vectorize well; the same operations everywhere, so the same bits).
struct MomentScale {
  float inv_n;
  double inv_n4;
};
inline MomentScale momentScale(std::int64_t n) {
  const double nd = static_cast<double>(n);
  return {1.0f / static_cast<float>(n), 1.0 / (nd * nd * nd * nd)};
}

// Sliding column sums of the powers of one band: element pad + i is image column-channel i; the pads
// stay zero, so a window reaching past the left or right border sums zeros there.
struct ColumnSums {
  std::vector<std::int32_t> c1, c2, c3;
  std::vector<std::uint32_t> c4;  // <= 15 * 128^4 < 2^32
  void resize(std::size_t n) {
    c1.assign(n, 0);
    c2.assign(n, 0);
    c3.assign(n, 0);
    c4.assign(n, 0);
  }
  void clear() {
    std::fill(c1.begin(), c1.end(), 0);
    std::fill(c2.begin(), c2.end(), 0);
    std::fill(c3.begin(), c3.end(), 0);
    std::fill(c4.begin(), c4.end(), 0u);
  }
};

// c += powers(add) - powers(sub), for n values; either row may be null (a row outside the image).
SELFLOC_VECTOR_CLONES
void updateColumns(std::int32_t* __restrict c1, std::int32_t* __restrict c2, std::int32_t* __restrict c3,
                   std::uint32_t* __restrict c4, const std::uint8_t* __restrict add,
                   const std::uint8_t* __restrict sub, std::size_t n) {
  if (add && sub) {
    for (std::size_t i = 0; i < n; ++i) {
      const std::int32_t a = static_cast<std::int32_t>(add[i]) - kCentre;
      const std::int32_t s = static_cast<std::int32_t>(sub[i]) - kCentre;
      const std::int32_t a2 = a * a, s2 = s * s;
      c1[i] += a - s;
      c2[i] += a2 - s2;
      c3[i] += a2 * a - s2 * s;
      c4[i] += static_cast<std::uint32_t>(a2 * a2) - static_cast<std::uint32_t>(s2 * s2);
    }
  } else if (add) {
    for (std::size_t i = 0; i < n; ++i) {
      const std::int32_t a = static_cast<std::int32_t>(add[i]) - kCentre;
      const std::int32_t a2 = a * a;
      c1[i] += a;
      c2[i] += a2;
      c3[i] += a2 * a;
      c4[i] += static_cast<std::uint32_t>(a2 * a2);
    }
  } else if (sub) {
    for (std::size_t i = 0; i < n; ++i) {
      const std::int32_t s = static_cast<std::int32_t>(sub[i]) - kCentre;
      const std::int32_t s2 = s * s;
      c1[i] -= s;
      c2[i] -= s2;
      c3[i] -= s2 * s;
      c4[i] -= static_cast<std::uint32_t>(s2 * s2);
    }
  }
}

// Horizontal window sums of the column sums and eq. 9 for column-channels [i0, i1), all with N pixels
// in their window. c* point at image column-channel 0 of the padded arrays; C = channels, the distance
// between horizontal neighbours. Outputs go to mean[out0 + i - i0], m4[...].
template <int K, int C>
inline __attribute__((always_inline)) void combineRunK(const std::int32_t* __restrict c1,
                                                       const std::int32_t* __restrict c2,
                                                       const std::int32_t* __restrict c3,
                                                       const std::uint32_t* __restrict c4, std::size_t i0,
                                                       std::size_t i1, std::int64_t n, float* __restrict mean,
                                                       float* __restrict m4) {
  constexpr int h = K / 2;
  const std::uint64_t n1 = static_cast<std::uint64_t>(n);
  const std::uint64_t k4n2 = 4 * n1 * n1, k6n = 6 * n1, n3 = n1 * n1 * n1;
  const std::int32_t centre_sum = kCentre * static_cast<std::int32_t>(n);
  const MomentScale scale = momentScale(n);
  const std::size_t count = i1 - i0;
  const std::ptrdiff_t first = static_cast<std::ptrdiff_t>(i0) - h * C;  // >= -pad: inside the padded arrays
  c1 += first;
  c2 += first;
  c3 += first;
  c4 += first;
  for (std::size_t i = 0; i < count; ++i) {
    std::int32_t s1 = 0, s2 = 0, s3 = 0;
    std::uint64_t s4 = 0;
    for (int d = 0; d < K; ++d) {
      s1 += c1[i + d * C];
      s2 += c2[i + d * C];
      s3 += c3[i + d * C];
      s4 += c4[i + d * C];
    }
    // Q = N^3 S4 - 4 N^2 S1 S3 + 6 N S1^2 S2 - 3 S1^4 in 64-bit modular arithmetic: every term is
    // formed exactly mod 2^64 and the true Q lies in [0, 2^63), so the result is exact.
    const std::int32_t a2 = s1 * s1;  // <= (15^2 * 128)^2 < 2^31
    const std::uint64_t t13 = static_cast<std::uint64_t>(static_cast<std::int64_t>(s1) * s3);
    const std::uint64_t t112 = static_cast<std::uint64_t>(static_cast<std::int64_t>(a2) * s2);
    const std::uint64_t t1111 = static_cast<std::uint64_t>(static_cast<std::int64_t>(a2) * a2);
    const std::uint64_t q = n3 * s4 - k4n2 * t13 + k6n * t112 - 3 * t1111;
    mean[i] = static_cast<float>(s1 + centre_sum) * scale.inv_n;
    m4[i] = static_cast<float>(static_cast<double>(static_cast<std::int64_t>(q)) * scale.inv_n4);
  }
}

template <int C>
inline __attribute__((always_inline)) void combineRunC(int window, const std::int32_t* c1, const std::int32_t* c2, const std::int32_t* c3,
                 const std::uint32_t* c4, std::size_t i0, std::size_t i1, std::int64_t n, float* mean, float* m4) {
  switch (window) {
#define SELFLOC_CASE(K) \
  case K:               \
    return combineRunK<K, C>(c1, c2, c3, c4, i0, i1, n, mean, m4);
    SELFLOC_CASE(1)
    SELFLOC_CASE(3)
    SELFLOC_CASE(5)
    SELFLOC_CASE(7)
    SELFLOC_CASE(9)
    SELFLOC_CASE(11)
    SELFLOC_CASE(13)
    SELFLOC_CASE(15)
#undef SELFLOC_CASE
  }
}

SELFLOC_VECTOR_CLONES
void combineRun(int window, const std::int32_t* c1, const std::int32_t* c2, const std::int32_t* c3,
                const std::uint32_t* c4, std::ptrdiff_t channels, std::size_t i0, std::size_t i1, std::int64_t n,
                float* mean, float* m4, std::size_t out0) {
  mean += out0;
  m4 += out0;
  switch (channels) {
    case 1: return combineRunC<1>(window, c1, c2, c3, c4, i0, i1, n, mean, m4);
    case 2: return combineRunC<2>(window, c1, c2, c3, c4, i0, i1, n, mean, m4);
    case 3: return combineRunC<3>(window, c1, c2, c3, c4, i0, i1, n, mean, m4);
    case 4: return combineRunC<4>(window, c1, c2, c3, c4, i0, i1, n, mean, m4);
  }
}

// Bilinear blend out = a * (1 - t) + b * t for n values (t = 0 returns a exactly, t = 1 b).
SELFLOC_VECTOR_CLONES
void blendRows(const float* __restrict a, const float* __restrict b, float t, float* __restrict out,
               std::size_t n) {
  const float s = 1.0f - t;
  for (std::size_t i = 0; i < n; ++i) out[i] = a[i] * s + b[i] * t;
}

// Horizontal linear interpolation out[i] = src[ia[i]] * (1 - w[i]) + src[ib[i]] * w[i] (w = 0 at a
// grid column: src exactly).
SELFLOC_VECTOR_CLONES
void interpolateRow(const float* __restrict src, const std::int32_t* __restrict ia, const std::int32_t* __restrict ib,
                    const float* __restrict w, float* __restrict out, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) out[i] = src[ia[i]] * (1.0f - w[i]) + src[ib[i]] * w[i];
}

// gridCoordinates(size, step).size(), without building it.
std::size_t gridCount(int size, int step) {
  const std::size_t n = static_cast<std::size_t>((size + step - 1) / step) + ((size - 1) % step != 0 ? 1 : 0);
  return std::max<std::size_t>(n, 2);
}

int clippedCount(int i, int h, int size) { return std::min(size - 1, i + h) - std::max(0, i - h) + 1; }

void checkView(const ImageView8& image) {
  if (image.channels < 1 || image.channels > 4)
    throw InvalidArgument("moment image: channels must be 1 .. 4, got " + std::to_string(image.channels));
  if (image.width <= 0 || image.height <= 0 || !image.data)
    throw InvalidArgument("moment image: empty image (" + std::to_string(image.width) + " x " +
                          std::to_string(image.height) + ")");
  if (image.stride_bytes < static_cast<std::ptrdiff_t>(image.width) * image.channels)
    throw InvalidArgument("moment image: stride " + std::to_string(image.stride_bytes) +
                          " bytes is shorter than a row of " + std::to_string(image.width) + " x " +
                          std::to_string(image.channels) + " bytes");
}

void shape(MomentImage& out, const ImageView8& image) {
  const std::size_t n = static_cast<std::size_t>(image.width) * image.height * image.channels;
  out.width = image.width;
  out.height = image.height;
  out.channels = image.channels;
  if (out.mean.size() != n) out.mean.resize(n);
  if (out.moment4.size() != n) out.moment4.resize(n);
}

// Runs of columns whose windows hold the same number of columns (clipped at the left and right
// borders: the border columns one by one, the interior in one run), found once per image width.
struct ColumnRun {
  int u0, u1, cols_in;
};
std::vector<ColumnRun> columnRuns(int width, int window) {
  const int h = window / 2;
  std::vector<ColumnRun> runs;
  for (int u = 0; u < width;) {
    const int cols_in = clippedCount(u, h, width);
    int u_end = u + 1;
    while (u_end < width && clippedCount(u_end, h, width) == cols_in) ++u_end;
    runs.push_back({u, u_end, cols_in});
    u = u_end;
  }
  return runs;
}

// Eq. 9 for every column of one row whose windows hold rows_in rows.
void combineRow(int window, const ColumnSums& cs, std::size_t pad, const std::vector<ColumnRun>& runs, int channels,
                int rows_in, float* mean, float* m4) {
  for (const ColumnRun& r : runs)
    combineRun(window, cs.c1.data() + pad, cs.c2.data() + pad, cs.c3.data() + pad, cs.c4.data() + pad, channels,
               static_cast<std::size_t>(r.u0) * channels, static_cast<std::size_t>(r.u1) * channels,
               static_cast<std::int64_t>(rows_in) * r.cols_in, mean, m4, static_cast<std::size_t>(r.u0) * channels);
}

}  // namespace

MomentValue momentFromSums(std::int64_t s1, std::uint64_t q, std::int64_t n) {
  const MomentScale scale = momentScale(n);
  return {static_cast<float>(s1) * scale.inv_n,
          static_cast<float>(static_cast<double>(static_cast<std::int64_t>(q)) * scale.inv_n4)};
}

void MomentImageOptions::validate() const {
  if (window_px < 1 || window_px > kMaxWindow || window_px % 2 == 0)
    throw InvalidArgument("moment image: window_px must be odd and in [1, " + std::to_string(kMaxWindow) +
                          "], got " + std::to_string(window_px));
  if (grid_step_px < 1)
    throw InvalidArgument("moment image: grid_step_px must be >= 1, got " + std::to_string(grid_step_px));
  if (threads < 0) throw InvalidArgument("moment image: threads must be >= 0, got " + std::to_string(threads));
}

struct MomentKernel::Workspace {
  std::vector<ColumnSums> sums;  // one per band (dense) or per chunk of grid rows (sparse)
  std::size_t padded = 0;        // length of each column-sum array
  std::vector<ColumnRun> runs;   // columnRuns(width, window)
  // Sparse, per chunk: one grid row's moments at every column (kRowBuffers rows: the combined row, and
  // the previous and the current grid row interpolated horizontally; mean and m4 each).
  static constexpr std::size_t kRowBuffers = 6;
  std::vector<float> rows;
  std::vector<int> grid_u, grid_v;
  // Per column-channel of a row: where its left and right grid values are, and the right one's weight.
  std::vector<std::int32_t> ia, ib;
  std::vector<float> weight;
  int width = -1, height = -1, channels = -1, window = -1, step = -1;

  float* row(std::size_t slot, std::size_t k) {
    const std::size_t n = static_cast<std::size_t>(width) * channels;
    return rows.data() + (slot * kRowBuffers + k) * n;
  }

  void prepare(const ImageView8& image, int window_px, int step_px, std::size_t slots, bool sparse) {
    const int h = window_px / 2;
    const std::size_t padded_now = static_cast<std::size_t>(image.width + 2 * h) * image.channels;
    const std::size_t row_values = static_cast<std::size_t>(image.width) * image.channels;
    if (image.width != width || image.height != height || image.channels != channels || window_px != window ||
        step_px != step || padded_now != padded) {
      width = image.width;
      height = image.height;
      channels = image.channels;
      window = window_px;
      step = step_px;
      padded = padded_now;
      sums.clear();
      rows.clear();
      runs = columnRuns(width, window);
      grid_u = gridCoordinates(width, step);
      grid_v = gridCoordinates(height, step);
      ia.assign(row_values, 0);
      ib.assign(row_values, 0);
      weight.assign(row_values, 0.0f);
      for (std::size_t j = 0; j + 1 < grid_u.size(); ++j)
        for (int u = grid_u[j]; u <= grid_u[j + 1]; ++u) {
          if (u == grid_u[j + 1] && j + 2 < grid_u.size()) break;  // the next interval starts here
          const int span = grid_u[j + 1] - grid_u[j];
          const float t = span > 0 ? static_cast<float>(u - grid_u[j]) / static_cast<float>(span) : 0.0f;
          for (int c = 0; c < channels; ++c) {
            const std::size_t i = static_cast<std::size_t>(u) * channels + c;
            ia[i] = grid_u[j] * channels + c;
            ib[i] = grid_u[j + 1] * channels + c;
            weight[i] = t;
          }
        }
    }
    if (sums.size() < slots) {
      sums.resize(slots);
      for (auto& cs : sums)
        if (cs.c1.size() != padded) cs.resize(padded);
    }
    if (sparse && rows.size() < slots * kRowBuffers * row_values) rows.assign(slots * kRowBuffers * row_values, 0.0f);
  }
};

MomentKernel::MomentKernel(const MomentImageOptions& options) : options_(options) {
  options_.validate();
  arena_ = options_.threads > 0 ? std::make_unique<tbb::task_arena>(options_.threads)
                                : std::make_unique<tbb::task_arena>();
  ws_ = std::make_unique<Workspace>();
}
MomentKernel::~MomentKernel() = default;
MomentKernel::MomentKernel(MomentKernel&&) noexcept = default;
MomentKernel& MomentKernel::operator=(MomentKernel&&) noexcept = default;

int MomentKernel::threads() const { return arena_->max_concurrency(); }

std::vector<int> MomentKernel::gridCoordinates(int size, int step) {
  std::vector<int> g;
  for (int i = 0; i < size; i += step) g.push_back(i);
  if (g.empty() || g.back() != size - 1) g.push_back(size - 1);
  if (g.size() == 1) g.push_back(size - 1);  // a 1-pixel axis: a degenerate interval of one point
  return g;
}

void MomentKernel::dense(const ImageView8& image, MomentImage& out) {
  checkView(image);
  const int W = image.width, H = image.height, C = image.channels, K = options_.window_px, h = K / 2;
  // Bands of rows; one band on one thread (a band re-sums window_px rows at its start). Every value is
  // the same integer computation whatever the banding, so the output is identical at every thread count.
  const int band_rows = threads() == 1 ? H : kBandRows;
  const std::size_t bands = static_cast<std::size_t>((H + band_rows - 1) / band_rows);
  ws_->prepare(image, K, options_.grid_step_px, bands, false);
  shape(out, image);
  const std::size_t row_len = static_cast<std::size_t>(W) * C;
  const std::size_t pad = static_cast<std::size_t>(h) * C;
  Workspace& ws = *ws_;
  auto rowPtr = [&](int v) { return image.data + static_cast<std::ptrdiff_t>(v) * image.stride_bytes; };

  arena_->execute([&] {
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, bands, 1),
        [&](const tbb::blocked_range<std::size_t>& range) {
          for (std::size_t b = range.begin(); b != range.end(); ++b) {
            ColumnSums& cs = ws.sums[b];
            cs.clear();
            const int r0 = static_cast<int>(b) * band_rows, r1 = std::min(H, r0 + band_rows);
            for (int v = std::max(0, r0 - h); v <= std::min(H - 1, r0 + h); ++v)
              updateColumns(cs.c1.data() + pad, cs.c2.data() + pad, cs.c3.data() + pad, cs.c4.data() + pad,
                            rowPtr(v), nullptr, row_len);
            for (int v = r0; v < r1; ++v) {
              const int rows_in = clippedCount(v, h, H);
              float* mean = out.mean.data() + static_cast<std::size_t>(v) * row_len;
              float* m4 = out.moment4.data() + static_cast<std::size_t>(v) * row_len;
              combineRow(K, cs, pad, ws.runs, C, rows_in, mean, m4);
              if (v + 1 < r1) {
                const int add = v + h + 1, sub = v - h;
                updateColumns(cs.c1.data() + pad, cs.c2.data() + pad, cs.c3.data() + pad, cs.c4.data() + pad,
                              add < H ? rowPtr(add) : nullptr, sub >= 0 ? rowPtr(sub) : nullptr, row_len);
              }
            }
          }
        },
        tbb::simple_partitioner());
  });
}

void MomentKernel::sparse(const ImageView8& image, MomentImage& out) {
  checkView(image);
  const int H = image.height, C = image.channels, K = options_.window_px, h = K / 2;
  const int step = options_.grid_step_px;
  // Chunks of grid intervals (the rows from one grid row to the next). A chunk slides its own column sums from grid row to grid row, computes eq. 9 on each
  // grid row, interpolates it horizontally, and blends every output row of its intervals from the two
  // grid rows around it while they are in cache (the paper's saving: eq. 9 on the grid rows only).
  const std::size_t intervals = gridCount(H, step) - 1;  // gridCoordinates gives >= 2 coordinates
  // A chunk computes its first grid row again (the previous chunk's last): one chunk on one thread.
  // The grid rows are exact whether slid or rebuilt, so the output is identical at every thread count.
  const std::size_t chunk_intervals = threads() == 1 ? intervals : 8;
  const std::size_t chunks = (intervals + chunk_intervals - 1) / chunk_intervals;
  ws_->prepare(image, K, step, chunks, true);
  shape(out, image);
  Workspace& ws = *ws_;
  const std::size_t row_len = static_cast<std::size_t>(image.width) * C;
  const std::size_t pad = static_cast<std::size_t>(h) * C;
  auto rowPtr = [&](int v) { return image.data + static_cast<std::ptrdiff_t>(v) * image.stride_bytes; };
  auto addRows = [&](ColumnSums& cs, int v) {  // the column sums of the window of row v, from zero
    cs.clear();
    for (int r = std::max(0, v - h); r <= std::min(H - 1, v + h); ++r)
      updateColumns(cs.c1.data() + pad, cs.c2.data() + pad, cs.c3.data() + pad, cs.c4.data() + pad, rowPtr(r),
                    nullptr, row_len);
  };

  arena_->execute([&] {
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, chunks, 1),
        [&](const tbb::blocked_range<std::size_t>& range) {
          for (std::size_t chunk = range.begin(); chunk != range.end(); ++chunk) {
            ColumnSums& cs = ws.sums[chunk];
            float *cmean = ws.row(chunk, 0), *cm4 = ws.row(chunk, 1);
            float *prev_mean = ws.row(chunk, 2), *prev_m4 = ws.row(chunk, 3);
            float *cur_mean = ws.row(chunk, 4), *cur_m4 = ws.row(chunk, 5);
            const std::size_t i0 = chunk * chunk_intervals, i1 = std::min(intervals, i0 + chunk_intervals);
            // Grid row g (eq. 9 at every column, then the grid columns interpolated), the column sums
            // moved from grid row `from` (-1: built from zero).
            auto gridRow = [&](std::size_t g, int from, float* mean, float* m4) {
              const int v = ws.grid_v[g];
              if (from < 0 || from >= v || v - from >= K) {
                addRows(cs, v);
              } else {
                for (int r = from + 1; r <= v; ++r) {
                  const int add = r + h, sub = r - h - 1;
                  updateColumns(cs.c1.data() + pad, cs.c2.data() + pad, cs.c3.data() + pad, cs.c4.data() + pad,
                                add < H ? rowPtr(add) : nullptr, sub >= 0 ? rowPtr(sub) : nullptr, row_len);
                }
              }
              combineRow(K, cs, pad, ws.runs, C, clippedCount(v, h, H), cmean, cm4);
              interpolateRow(cmean, ws.ia.data(), ws.ib.data(), ws.weight.data(), mean, row_len);
              interpolateRow(cm4, ws.ia.data(), ws.ib.data(), ws.weight.data(), m4, row_len);
            };
            gridRow(i0, -1, prev_mean, prev_m4);
            for (std::size_t i = i0; i < i1; ++i) {
              const int va = ws.grid_v[i], vb = ws.grid_v[i + 1];
              gridRow(i + 1, va, cur_mean, cur_m4);
              for (int v = va; v < vb; ++v) {  // t = 0 at va: the grid row exactly
                const float t = static_cast<float>(v - va) / static_cast<float>(vb - va);
                const std::size_t o = static_cast<std::size_t>(v) * row_len;
                blendRows(prev_mean, cur_mean, t, out.mean.data() + o, row_len);
                blendRows(prev_m4, cur_m4, t, out.moment4.data() + o, row_len);
              }
              if (i + 1 == intervals) {  // the last row is the last grid row
                const std::size_t o = static_cast<std::size_t>(vb) * row_len;
                std::copy(cur_mean, cur_mean + row_len, out.mean.data() + o);
                std::copy(cur_m4, cur_m4 + row_len, out.moment4.data() + o);
              }
              std::swap(prev_mean, cur_mean);
              std::swap(prev_m4, cur_m4);
            }
          }
        },
        tbb::simple_partitioner());
  });
}

MomentImage momentImageReference(const ImageView8& image, int window_px) {
  checkView(image);
  MomentImageOptions{window_px, 1, 1}.validate();
  MomentImage out;
  shape(out, image);
  const int h = window_px / 2;
  for (int v = 0; v < image.height; ++v)
    for (int u = 0; u < image.width; ++u)
      for (int c = 0; c < image.channels; ++c) {
        std::int64_t n = 0, s1 = 0;
        for (int y = std::max(0, v - h); y <= std::min(image.height - 1, v + h); ++y)
          for (int x = std::max(0, u - h); x <= std::min(image.width - 1, u + h); ++x) {
            s1 += image.data[y * image.stride_bytes + x * image.channels + c];
            ++n;
          }
        // N^4 * sum (x - mean)^4 = sum (N x - S1)^4, in 128 bits; Q = that / N exactly.
        unsigned __int128 sum = 0;
        for (int y = std::max(0, v - h); y <= std::min(image.height - 1, v + h); ++y)
          for (int x = std::max(0, u - h); x <= std::min(image.width - 1, u + h); ++x) {
            const std::int64_t d = n * image.data[y * image.stride_bytes + x * image.channels + c] - s1;
            const unsigned __int128 d2 = static_cast<unsigned __int128>(d * d);
            sum += d2 * d2;
          }
        const auto q = static_cast<std::uint64_t>(sum / static_cast<unsigned __int128>(n));
        const MomentValue m = momentFromSums(s1, q, n);
        out.mean[out.index(u, v, c)] = m.mean;
        out.moment4[out.index(u, v, c)] = m.moment4;
      }
  return out;
}

}  // namespace selfloc
