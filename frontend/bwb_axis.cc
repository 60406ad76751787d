#include "frontend/bwb_axis.h"

#include <algorithm>
#include <cmath>

namespace collinear {

double RefineBwbAngle(const Detector& detector,
                      const cv::Mat& grey,
                      const PixelPoint& point,
                      int scale_index,
                      double angle_deg) {
  const int n = detector.bank().num_angles();
  const double step_deg = 180.0 / n;
  const int centre = static_cast<int>(std::lround(angle_deg / step_deg)) % n;
  double score[3];
  for (int j = -1; j <= 1; ++j) {
    score[j + 1] = detector.Verify(grey, point, scale_index, (centre + j + n) % n,
                                   /*search_radius_px=*/1, /*angle_neighbours=*/0)
                       .score;
  }
  const double curvature = score[0] - 2.0 * score[1] + score[2];
  if (!(curvature < 0.0)) return angle_deg;
  const double offset = std::clamp(0.5 * (score[0] - score[2]) / curvature, -1.0, 1.0);
  return std::fmod((centre + offset) * step_deg + 360.0, 180.0);
}

}  // namespace collinear
