#pragma once
// The moment image of eq. 9 composed of OpenCV calls (convertTo, multiply, boxFilter per power): the
// baseline of `selfloc bench moments` and an independent check of the kernel in the tests.
//   mean = box(x),  m4 = box(x^4) - 4 mean box(x^3) + 6 mean^2 box(x^2) - 3 mean^4
// The box filter is normalized over the window clipped to the image (BORDER_CONSTANT zeros divided by
// the clipped count), as the kernel's windows are. Values are centred on 128 first, as in the kernel,
// which keeps the float cancellation small.
#include <opencv2/core.hpp>

namespace selfloc::floorcam {

struct OpenCvMoments {
  cv::Mat mean;     // CV_32FC(channels)
  cv::Mat moment4;  // CV_32FC(channels)
};

// Reuses the buffers of `work` between calls.
struct OpenCvMomentsWork {
  cv::Mat x, p, s1, s2, s3, s4, count;
};

void momentsOpenCv(const cv::Mat& image8, int window_px, OpenCvMoments& out, OpenCvMomentsWork& work);

}  // namespace selfloc::floorcam
