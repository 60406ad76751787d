#include "frontend/templates.h"

#include <cmath>

#include "estimation/errors.h"

namespace collinear {

bool BwbGeometry::Check(std::string* error) const {
  if (!(stripe_width_mm > 0.0) || !std::isfinite(stripe_width_mm)) {
    if (error != nullptr) *error = "stripe_width_mm must be > 0";
    return false;
  }
  if (!(chuck_radius_mm > 0.0) || !std::isfinite(chuck_radius_mm)) {
    if (error != nullptr) *error = "chuck_radius_mm must be > 0";
    return false;
  }
  return true;
}

bool TemplateBankOptions::Check(std::string* error) const {
  auto fail = [error](const std::string& what) {
    if (error != nullptr) *error = what;
    return false;
  };
  if (!bwb.Check(error)) return false;
  if (!(focal_length_mm > 0.0)) return fail("focal_length_mm must be > 0");
  if (!(pixel_size_mm > 0.0)) return fail("pixel_size_mm must be > 0");
  if (!(min_distance_m > 0.0)) return fail("min_distance_m must be > 0");
  if (!(max_distance_m >= min_distance_m)) return fail("max_distance_m must be >= min_distance_m");
  if (!(scale_step > 1.0)) return fail("scale_step must be > 1");
  if (!(angle_step_deg > 0.0 && angle_step_deg <= 90.0)) {
    return fail("angle_step_deg must be in (0, 90]");
  }
  const double n = 180.0 / angle_step_deg;
  if (std::abs(n - std::round(n)) > 1e-9) return fail("angle_step_deg must divide 180");
  if (supersampling < 1 || supersampling > 32) return fail("supersampling must be in [1, 32]");
  return true;
}

cv::Mat RenderBwbTemplate(const BwbGeometry& bwb,
                          double px_per_mm,
                          double angle_deg,
                          int supersampling,
                          cv::Mat* mask,
                          double along_scale) {
  const double side_on_half_len = 1.5 * bwb.stripe_width_mm * px_per_mm;
  const double half_len = side_on_half_len * along_scale;   // along the axis, px
  const double half_wid = bwb.chuck_radius_mm * px_per_mm;  // across, px
  const double half_stripe = 0.5 * bwb.stripe_width_mm * px_per_mm * along_scale;
  const int half_side = static_cast<int>(std::ceil(std::hypot(side_on_half_len, half_wid)));
  const int side = 2 * half_side + 1;
  const double th = angle_deg * CV_PI / 180.0;
  const double ux = std::cos(th), uy = std::sin(th);
  // Per pixel: the covered fraction of the rectangle and of its white stripe.
  cv::Mat inside(side, side, CV_64F), white(side, side, CV_64F);
  const int n = supersampling;
  for (int r = 0; r < side; ++r) {
    for (int c = 0; c < side; ++c) {
      int in = 0, wh = 0;
      for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
          const double x = c - half_side - 0.5 + (i + 0.5) / n;
          const double y = r - half_side - 0.5 + (j + 0.5) / n;
          const double a = x * ux + y * uy;   // along the axis
          const double b = -x * uy + y * ux;  // across
          if (std::abs(a) <= half_len && std::abs(b) <= half_wid) {
            ++in;
            if (std::abs(a) <= half_stripe) ++wh;
          }
        }
      }
      inside.at<double>(r, c) = static_cast<double>(in) / (n * n);
      white.at<double>(r, c) = static_cast<double>(wh) / (n * n);
    }
  }
  // Mean grey of the pattern itself (weighted by coverage), for the pixels outside it.
  const double covered = cv::sum(inside)[0];
  const double mean = covered > 0 ? 255.0 * cv::sum(white)[0] / covered : 128.0;
  cv::Mat out(side, side, CV_8UC1);
  for (int r = 0; r < side; ++r) {
    for (int c = 0; c < side; ++c) {
      const double f = inside.at<double>(r, c);
      const double v = 255.0 * white.at<double>(r, c) + (1.0 - f) * mean;
      out.at<uchar>(r, c) = cv::saturate_cast<uchar>(v);
    }
  }
  if (mask != nullptr) *mask = inside >= 0.5;
  return out;
}

TemplateBank::TemplateBank(const TemplateBankOptions& options) : options_(options) {
  std::string error;
  if (!options.Check(&error)) {
    throw InputError("", 0, error.substr(0, error.find(' ')), "template bank: " + error);
  }
  num_angles_ = static_cast<int>(std::lround(180.0 / options.angle_step_deg));
  const double k = options.focal_length_mm / options.pixel_size_mm / 1000.0;  // px/mm at 1 m
  const double largest = k / options.min_distance_m, smallest = k / options.max_distance_m;
  const int num_scales =
      1 + static_cast<int>(
              std::ceil(std::log(largest / smallest) / std::log(options.scale_step) - 1e-9));
  for (int s = 0; s < num_scales; ++s) {
    px_per_mm_.push_back(largest / std::pow(options.scale_step, s));
    for (int a = 0; a < num_angles_; ++a) {
      BwbTemplate t;
      t.scale_index = s;
      t.angle_index = a;
      t.angle_deg = a * options.angle_step_deg;
      t.px_per_mm = px_per_mm_.back();
      t.image =
          RenderBwbTemplate(options.bwb, t.px_per_mm, t.angle_deg, options.supersampling, &t.mask);
      templates_.push_back(std::move(t));
    }
  }
}

const BwbTemplate& TemplateBank::at(int scale_index, int angle_index) const {
  return templates_.at(static_cast<size_t>(scale_index) * num_angles_ + angle_index);
}

double TemplateBank::DistanceM(int scale_index) const {
  return options_.focal_length_mm / options_.pixel_size_mm / 1000.0 / px_per_mm_[scale_index];
}

int TemplateBank::ScaleForDistance(double distance_m) const {
  if (!(distance_m > 0.0)) return 0;
  const double k = options_.focal_length_mm / options_.pixel_size_mm / 1000.0 / distance_m;
  int best = 0;
  double best_d = 1e300;
  for (int s = 0; s < num_scales(); ++s) {
    const double d = std::abs(std::log(px_per_mm_[s] / k));
    if (d < best_d) {
      best_d = d;
      best = s;
    }
  }
  return best;
}

}  // namespace collinear
