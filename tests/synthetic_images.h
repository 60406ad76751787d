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
// widths along the axis, 2 r across) and a grey chuck nose; each pixel the exact area average
// (8 x 8 samples) of the boxes, pixel centres at integers. centre is the middle of the white
// stripe; angle_deg the axis from +c toward +r.
inline void DrawDrill(cv::Mat* rgb,
                      const PixelPoint& centre,
                      double angle_deg,
                      double px_per_mm,
                      double stripe_mm,
                      double radius_mm,
                      const cv::Scalar& body_rgb = cv::Scalar(235, 195, 25)) {
  const double th = angle_deg * CV_PI / 180.0;
  const double ux = std::cos(th), uy = std::sin(th);
  const double w = stripe_mm * px_per_mm, r = radius_mm * px_per_mm;
  struct Box {
    double a0, a1, half_width;
    cv::Scalar colour;
  };
  // Later boxes cover earlier ones.
  const Box boxes[] = {{-1.5 * w - 8 * w, -1.5 * w, 1.3 * r, body_rgb},
                       {1.5 * w, 3.0 * w, 0.7 * r, cv::Scalar(150, 150, 155)},
                       {-1.5 * w, -0.5 * w, r, cv::Scalar(15, 15, 15)},
                       {-0.5 * w, 0.5 * w, r, cv::Scalar(240, 240, 240)},
                       {0.5 * w, 1.5 * w, r, cv::Scalar(15, 15, 15)}};
  const int reach = static_cast<int>(std::ceil(std::hypot(9.5 * w, 1.3 * r))) + 2;
  const int c0 = std::max(0, static_cast<int>(centre.c) - reach);
  const int c1 = std::min(rgb->cols - 1, static_cast<int>(centre.c) + reach);
  const int r0 = std::max(0, static_cast<int>(centre.r) - reach);
  const int r1 = std::min(rgb->rows - 1, static_cast<int>(centre.r) + reach);
  constexpr int kN = 8;
  for (int pr = r0; pr <= r1; ++pr) {
    for (int pc = c0; pc <= c1; ++pc) {
      cv::Vec3b& px = rgb->at<cv::Vec3b>(pr, pc);
      double sum[3] = {0, 0, 0};
      for (int j = 0; j < kN; ++j) {
        for (int i = 0; i < kN; ++i) {
          const double x = pc - 0.5 + (i + 0.5) / kN - centre.c;
          const double y = pr - 0.5 + (j + 0.5) / kN - centre.r;
          const double a = x * ux + y * uy, b = -x * uy + y * ux;
          cv::Scalar colour(px[0], px[1], px[2]);
          for (const Box& box : boxes) {
            if (a >= box.a0 && a < box.a1 && std::abs(b) <= box.half_width) colour = box.colour;
          }
          for (int k = 0; k < 3; ++k) sum[k] += colour[k];
        }
      }
      for (int k = 0; k < 3; ++k) px[k] = cv::saturate_cast<uchar>(sum[k] / (kN * kN));
    }
  }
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
