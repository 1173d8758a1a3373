#pragma once
// The moment image of paper section 2.2, eq. 9: for every pixel and every channel of an 8-bit image,
// the mean and the 4th-order central moment of the channel over a square window centred on the pixel.
// The 4th moment is low where the texture is uniform and high where it changes sharply (an obstacle's
// edge on the floor), which is what the dynamic threshold of the floor camera feeds on.
//
// Windows are clipped at the image border: a pixel near the edge uses the N pixels of its window that
// lie inside the image (eq. 9's "N # pixels in the region").
//
// Exactness. The power sums S1..S4 of 8-bit values over a window are integers, and the kernel keeps
// them as integers (sliding column sums, then a horizontal sum per window), so
//   Q = N^3 S4 - 4 N^2 S1 S3 + 6 N S1^2 S2 - 3 S1^4  =  N^4 * m4      (m4: the 4th central moment)
// is an exact integer; the only rounding is the final Q / N^4 (and S1 / N for the mean), done the same
// way by every implementation (momentFromSums). So the dense kernel is bit-identical to a brute-force
// reference and to itself at every thread count and banding. Values are centred on 128 first (the
// central moment does not change), which keeps the column sums of x^4 within 32 bits for windows up to
// 15 x 15 and Q below 2^63.
//
// Sparse: the paper's saving. Moments are computed only on a uniform grid of pixels (every
// grid_step_px-th row and column, plus the last row and column) and bilinearly interpolated in
// between; on the grid points they equal the dense kernel exactly.
//
// Parallel (oneTBB, the kernel's own task_arena): rows in bands (one band at one thread); each band
// slides its own column sums. Every value is the same exact integer computation whatever the banding,
// so the output is identical at every thread count. The sparse kernel blends each band's output rows
// from the two grid rows around them while those are in cache.
// The workspace is kept between calls: after the first frame of a size, a frame allocates nothing.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include <tbb/task_arena.h>


namespace selfloc {

// A read-only 8-bit image with interleaved channels: pixel (u, v) channel c is at
// data[v * stride_bytes + u * channels + c].
struct ImageView8 {
  const std::uint8_t* data = nullptr;
  int width = 0;
  int height = 0;
  int channels = 3;
  std::ptrdiff_t stride_bytes = 0;
};

struct MomentImageOptions {
  int window_px = 7;      // side of the square window (odd, 1 .. kMaxWindow); the paper gives no value
  int grid_step_px = 4;   // sparse kernel: grid spacing in pixels (>= 1; 1 = dense)
  int threads = 0;        // 0: all cores; the kernel owns its task_arena
  static constexpr int kMaxWindow = 15;  // the exact 32-bit column sums of x^4 hold up to 15 rows
  // Throws InvalidArgument unless window_px is odd and in [1, kMaxWindow], grid_step_px >= 1 and
  // threads >= 0.
  void validate() const;
};

// Per pixel and channel, interleaved like the input: index (v * width + u) * channels + c.
struct MomentImage {
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<float> mean;     // eq. 9, first formula: the window mean, in grey levels
  std::vector<float> moment4;  // eq. 9, second formula: the window's 4th central moment, grey levels^4
  std::size_t index(int u, int v, int c = 0) const {
    return (static_cast<std::size_t>(v) * width + u) * channels + c;
  }
};

// The rounding shared by every implementation: mean = S1 * (1 / N) and m4 = Q * (1 / N^4) (Q as above,
// exact; float and double reciprocals).
struct MomentValue {
  float mean;
  float moment4;
};
MomentValue momentFromSums(std::int64_t s1, std::uint64_t q, std::int64_t n);

class MomentKernel {
 public:
  // Throws InvalidArgument when options.validate() does.
  explicit MomentKernel(const MomentImageOptions& options = {});
  ~MomentKernel();
  MomentKernel(MomentKernel&&) noexcept;
  MomentKernel& operator=(MomentKernel&&) noexcept;

  const MomentImageOptions& options() const { return options_; }
  int threads() const;

  // Every pixel. `out` is resized when its size differs (so a reused `out` is not reallocated).
  // Throws InvalidArgument on an empty or inconsistent view (null data, stride < width * channels,
  // channels outside 1 .. 4).
  void dense(const ImageView8& image, MomentImage& out);
  // Grid points exactly, the rest bilinearly interpolated (see the file comment).
  void sparse(const ImageView8& image, MomentImage& out);

  // The grid of the sparse kernel along an axis of `size` pixels: 0, step, 2 step, ... and size - 1.
  static std::vector<int> gridCoordinates(int size, int step);

 private:
  struct Workspace;
  MomentImageOptions options_;
  std::unique_ptr<tbb::task_arena> arena_;
  std::unique_ptr<Workspace> ws_;
};

// The straightforward reference (serial, brute force per pixel, no sliding sums and no expansion of
// the moment): for the tests.
MomentImage momentImageReference(const ImageView8& image, int window_px);

}  // namespace selfloc
