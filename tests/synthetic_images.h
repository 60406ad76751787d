// Synthetic images with exactly known geometry for the frontend's tests and benchmarks: a
// band-limited texture (a sum of sinusoids) that can be evaluated at any real position, so that a
// shifted or warped copy is exact resampling, not interpolation; and the BWB stripe pattern.
#ifndef COLLINEAR_TESTS_SYNTHETIC_IMAGES_H_
#define COLLINEAR_TESTS_SYNTHETIC_IMAGES_H_

#include <cmath>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "estimation/types.h"

namespace collinear {
namespace testing {

// A smooth random texture: grey(c, r) = 128 + sum_k a_k sin(u_k c + v_k r + phi_k), with
// spatial frequencies |(u, v)| in [0.04, 0.6] rad/px (below Nyquist, so sampling is exact).
class SineTexture {
 public:
  explicit SineTexture(uint64_t seed, int terms = 24) {
    cv::RNG rng(seed);
    for (int k = 0; k < terms; ++k) {
      const double f = rng.uniform(0.04, 0.6), dir = rng.uniform(0.0, CV_PI);
      waves_.push_back({f * std::cos(dir), f * std::sin(dir), rng.uniform(0.0, 2 * CV_PI),
                        rng.uniform(4.0, 11.0)});
    }
  }
  double At(double c, double r) const {
    double v = 128.0;
    for (const Wave& w : waves_) v += w.amplitude * std::sin(w.u * c + w.v * r + w.phase);
    return v;
  }
  // The image whose pixel (c, r) shows the texture at warp^-1(c, r), where warp maps texture
  // positions to image positions: p' = M (p - centre) + centre + t. Gaussian noise of sigma_grey,
  // rounded to 8 bits.
  cv::Mat Render(int cols,
                 int rows,
                 const cv::Matx22d& m,
                 const cv::Vec2d& t,
                 double sigma_grey,
                 uint64_t noise_seed) const {
    const cv::Matx22d inv = m.inv();
    const cv::Vec2d centre(0.5 * (cols - 1), 0.5 * (rows - 1));
    // The texture position is affine in (c, r), so each wave's phase is alpha c + beta r + gamma
    // and sin splits into per-column and per-row factors: fast enough for 1292 x 964.
    const cv::Vec2d p0 = inv * (-centre - t) + centre;
    std::vector<double> value(static_cast<size_t>(rows) * cols, 128.0);
    std::vector<double> sc(cols), cc(cols);
    for (const Wave& w : waves_) {
      const double alpha = w.u * inv(0, 0) + w.v * inv(1, 0);
      const double beta = w.u * inv(0, 1) + w.v * inv(1, 1);
      const double gamma = w.u * p0[0] + w.v * p0[1] + w.phase;
      for (int c = 0; c < cols; ++c) {
        sc[c] = std::sin(alpha * c);
        cc[c] = std::cos(alpha * c);
      }
      for (int r = 0; r < rows; ++r) {
        const double sr = w.amplitude * std::sin(beta * r + gamma);
        const double cr = w.amplitude * std::cos(beta * r + gamma);
        double* row = &value[static_cast<size_t>(r) * cols];
        for (int c = 0; c < cols; ++c) row[c] += sc[c] * cr + cc[c] * sr;
      }
    }
    cv::Mat image(rows, cols, CV_8UC1);
    cv::RNG rng(noise_seed);
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < cols; ++c) {
        const double v = value[static_cast<size_t>(r) * cols + c] +
                         (sigma_grey > 0 ? rng.gaussian(sigma_grey) : 0.0);
        image.at<uchar>(r, c) = cv::saturate_cast<uchar>(v);
      }
    }
    return image;
  }
  cv::Mat Render(int cols, int rows) const {
    return Render(cols, rows, cv::Matx22d::eye(), cv::Vec2d(0, 0), 0.0, 1);
  }

 private:
  struct Wave {
    double u, v, phase, amplitude;
  };
  std::vector<Wave> waves_;
};

// Where Render's warp sends the texture position p.
inline PixelPoint WarpPoint(const PixelPoint& p,
                            int cols,
                            int rows,
                            const cv::Matx22d& m,
                            const cv::Vec2d& t) {
  const cv::Vec2d centre(0.5 * (cols - 1), 0.5 * (rows - 1));
  const cv::Vec2d q = m * (cv::Vec2d(p.c, p.r) - centre) + centre + t;
  return {q[0], q[1]};
}

// A grid of points with the given margin, spacing pixels apart.
inline std::vector<PixelPoint> GridPoints(int cols, int rows, int margin, int n_c, int n_r) {
  std::vector<PixelPoint> points;
  for (int j = 0; j < n_r; ++j) {
    for (int i = 0; i < n_c; ++i) {
      points.push_back({margin + (cols - 1 - 2.0 * margin) * (i + 0.37) / n_c,
                        margin + (rows - 1 - 2.0 * margin) * (j + 0.61) / n_r});
    }
  }
  return points;
}

// Draws the drill as the cameras see it, independently of the template bank: the body (a box of
// body_rgb, 2.6 r wide, 8 stripes long) behind the chuck, the black-white-black stripes (3 stripe
// widths along the axis, 2 r across) and a grey chuck nose, with sub-pixel, anti-aliased
// polygons. centre is the middle of the white stripe; angle_deg the axis from +c toward +r.
inline void DrawDrill(cv::Mat* rgb,
                      const PixelPoint& centre,
                      double angle_deg,
                      double px_per_mm,
                      double stripe_mm,
                      double radius_mm,
                      const cv::Scalar& body_rgb = cv::Scalar(235, 195, 25)) {
  const double th = angle_deg * CV_PI / 180.0;
  const cv::Point2d u(std::cos(th), std::sin(th)), v(-std::sin(th), std::cos(th));
  const cv::Point2d o(centre.c, centre.r);
  const double w = stripe_mm * px_per_mm, r = radius_mm * px_per_mm;
  auto box = [&](double a0, double a1, double half_width, const cv::Scalar& colour) {
    constexpr int kShift = 8;
    std::vector<cv::Point> pts;
    for (const cv::Point2d& p : {o + u * a0 - v * half_width, o + u * a1 - v * half_width,
                                 o + u * a1 + v * half_width, o + u * a0 + v * half_width}) {
      // fillConvexPoly's sub-pixel points address pixel centres at integers, as we do.
      pts.emplace_back(cvRound(p.x * (1 << kShift)), cvRound(p.y * (1 << kShift)));
    }
    cv::fillConvexPoly(*rgb, pts, colour, cv::LINE_AA, kShift);
  };
  box(-1.5 * w - 8 * w, -1.5 * w, 1.3 * r, body_rgb);          // body
  box(1.5 * w, 1.5 * w + 1.5 * w, 0.7 * r, cv::Scalar(150, 150, 155));  // chuck nose
  box(-1.5 * w, -0.5 * w, r, cv::Scalar(15, 15, 15));           // black
  box(-0.5 * w, 0.5 * w, r, cv::Scalar(240, 240, 240));         // white
  box(0.5 * w, 1.5 * w, r, cv::Scalar(15, 15, 15));             // black
}

// A room-like RGB background: a low-contrast grey texture.
inline cv::Mat Background(int cols, int rows, uint64_t seed) {
  const cv::Mat grey = SineTexture(seed, 12).Render(cols, rows);
  cv::Mat soft, rgb;
  grey.convertTo(soft, CV_8U, 0.4, 60);
  cv::cvtColor(soft, rgb, cv::COLOR_GRAY2RGB);
  return rgb;
}

}  // namespace testing
}  // namespace collinear

#endif  // COLLINEAR_TESTS_SYNTHETIC_IMAGES_H_
