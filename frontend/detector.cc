#include "frontend/detector.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "estimation/errors.h"

namespace collinear {

bool DetectorOptions::Check(std::string* error) const {
  if (!templates.Check(error)) return false;
  auto fail = [error](const std::string& what) {
    if (error != nullptr) *error = what;
    return false;
  };
  for (int i = 0; i < 3; ++i) {
    const double hi = i == 0 ? 180.0 : 255.0;
    if (!(hsv_low[i] >= 0 && hsv_high[i] <= hi && hsv_low[i] <= hsv_high[i])) {
      return fail("hsv_low/hsv_high must satisfy 0 <= low <= high <= (180, 255, 255)");
    }
  }
  if (min_blob_px < 0) return fail("min_blob_px must be >= 0");
  if (segmentation_cell_px < 1 || segmentation_cell_px > 16) {
    return fail("segmentation_cell_px must be in [1, 16]");
  }
  if (!(coarse_min_stripe_px >= 0.0)) return fail("coarse_min_stripe_px must be >= 0");
  if (!(min_stddev_grey >= 0.0)) return fail("min_stddev_grey must be >= 0");
  if (!(body_radius_mm > 0.0)) return fail("body_radius_mm must be > 0");
  if (!(body_length_mm > 0.0)) return fail("body_length_mm must be > 0");
  if (!(min_elongation >= 1.0)) return fail("min_elongation must be >= 1");
  if (!(max_elongation_factor >= 1.0)) return fail("max_elongation_factor must be >= 1");
  if (!(blob_scale_tolerance >= 1.0)) return fail("blob_scale_tolerance must be >= 1");
  if (blob_scales < 1) return fail("blob_scales must be >= 1");
  if (blob_angle_neighbours < 0) return fail("blob_angle_neighbours must be >= 0");
  if (!(blob_window_stripes >= 0.0)) return fail("blob_window_stripes must be >= 0");
  if (blob_window_min_px < 0) return fail("blob_window_min_px must be >= 0");
  if (!(oblique_margin >= 0.0)) return fail("oblique_margin must be >= 0");
  if (handle_max_grey < 0 || handle_max_grey > 255)
    return fail("handle_max_grey must be in [0, 255]");
  if (!(handle_reach_widths >= 0.0)) return fail("handle_reach_widths must be >= 0");
  if (!(handle_min_offset >= 0.0)) return fail("handle_min_offset must be >= 0");
  if (handle_min_px < 0) return fail("handle_min_px must be >= 0");
  PeakOptions p = peaks;
  if (p.suppression_radius_px < 0) p.suppression_radius_px = 0;  // < 0 means automatic
  return p.Check(error);
}

namespace {
DetectorOptions Checked(const DetectorOptions& options) {
  std::string error;
  if (!options.Check(&error)) {
    throw InputError("", 0, error.substr(0, error.find(' ')), "detector: " + error);
  }
  return options;
}
}  // namespace

namespace {
// Matches every angle of scale set s over image and keeps, per template centre, the best rho and
// the scale and angle that gave it (best_scale may be null). False when the image is smaller
// than the templates.
bool MatchAllAngles(const cv::Mat& image,
                    const TemplateBank& bank,
                    int s,
                    double min_stddev_grey,
                    cv::Mat* best,
                    cv::Mat* best_scale,
                    cv::Mat* best_angle) {
  const int side = bank.side_px(s);
  if (image.cols < side || image.rows < side) return false;
  const int h = side / 2;
  const cv::Mat flat =
      min_stddev_grey > 0.0 ? FlatWindows(image, cv::Size(side, side), min_stddev_grey) : cv::Mat();
  cv::Mat scores, better;
  for (int a = 0; a < bank.num_angles(); ++a) {
    NccMap(image, bank.at(s, a).image, flat, &scores);
    const cv::Rect centres(h, h, scores.cols, scores.rows);
    cv::Mat b = (*best)(centres);
    cv::compare(scores, b, better, cv::CMP_GT);
    scores.copyTo(b, better);
    if (best_scale != nullptr) (*best_scale)(centres).setTo(s, better);
    (*best_angle)(centres).setTo(a, better);
  }
  return true;
}

// The bank at half the image scale: twice the pixel size, the same scale sets, and every other
// angle (the full-resolution refinement tries the angles either side).
TemplateBankOptions HalfScale(TemplateBankOptions options) {
  options.pixel_size_mm *= 2.0;
  const double n = 180.0 / (2.0 * options.angle_step_deg);
  if (std::abs(n - std::round(n)) < 1e-9) options.angle_step_deg *= 2.0;
  return options;
}
}  // namespace

Detector::Detector(const DetectorOptions& options)
    : options_(Checked(options)),
      bank_(options.templates),
      coarse_bank_(HalfScale(options.templates)) {}

cv::Mat Detector::ColourMask(const cv::Mat& rgb) const {
  if (rgb.type() != CV_8UC3) throw std::invalid_argument("ColourMask: CV_8UC3 RGB image");
  const int k = options_.segmentation_cell_px;
  cv::Mat small, hsv, mask;
  if (k > 1) {
    cv::resize(rgb, small, cv::Size((rgb.cols + k - 1) / k, (rgb.rows + k - 1) / k), 0, 0,
               cv::INTER_AREA);
  } else {
    small = rgb;
  }
  cv::cvtColor(small, hsv, cv::COLOR_RGB2HSV);
  cv::inRange(hsv, options_.hsv_low, options_.hsv_high, mask);
  return mask;
}

std::vector<Detector::Blob> Detector::BodyBlobs(const cv::Mat& body_mask) const {
  const int k = options_.segmentation_cell_px;
  // Only the box around the body-colour cells is labelled: a window's mask (WindowImages, the
  // re-search and the detection around a prediction) is frame-sized but zero outside a few
  // cells, and labelling the whole of it was most of a re-search's colour work. The components
  // inside the box are the whole mask's, in the same raster order; their centroids are moved
  // back by the box's corner below.
  const cv::Rect box = cv::boundingRect(body_mask);
  if (box.empty()) return {};
  cv::Mat labels, stats, centroids;
  const int n =
      cv::connectedComponentsWithStats(body_mask(box), labels, stats, centroids, 8, CV_32S);
  for (int i = 1; i < n; ++i) {
    centroids.at<double>(i, 0) += box.x;
    centroids.at<double>(i, 1) += box.y;
  }
  // Second moments per blob, in cells (one pass over the labels).
  std::vector<double> sxx(n, 0.0), syy(n, 0.0), sxy(n, 0.0);
  for (int r = 0; r < labels.rows; ++r) {
    const int* l = labels.ptr<int>(r);
    for (int c = 0; c < labels.cols; ++c) {
      const int i = l[c];
      if (i == 0) continue;
      const double dx = c + box.x - centroids.at<double>(i, 0);
      const double dy = r + box.y - centroids.at<double>(i, 1);
      sxx[i] += dx * dx;
      syy[i] += dy * dy;
      sxy[i] += dx * dy;
    }
  }
  const TemplateBank& bank = bank_;
  const double ppm_near = bank.px_per_mm(0), ppm_far = bank.px_per_mm(bank.num_scales() - 1);
  const double tol = options_.blob_scale_tolerance;
  const double max_elongation = (options_.body_length_mm / (2.0 * options_.body_radius_mm) + 1.0) *
                                options_.max_elongation_factor;
  std::vector<Blob> out;
  for (int i = 1; i < n; ++i) {
    const int area = stats.at<int>(i, cv::CC_STAT_AREA);
    if (area * k * k < options_.min_blob_px || area < 3) continue;
    const double a = sxx[i] / area, b = syy[i] / area, c = sxy[i] / area;
    const double mean = 0.5 * (a + b), diff = std::sqrt(0.25 * (a - b) * (a - b) + c * c);
    const double l1 = mean + diff, l2 = std::max(0.0, mean - diff);
    // A uniform run of N cells has variance (N^2 - 1) / 12.
    Blob blob;
    blob.length_px = k * std::sqrt(12.0 * l1 + 1.0);
    blob.width_px = k * std::sqrt(12.0 * l2 + 1.0);
    blob.area_px = area * k * k;
    const double elongation = blob.length_px / blob.width_px;
    if (elongation < options_.min_elongation || elongation > max_elongation) continue;
    blob.px_per_mm = blob.width_px / (2.0 * options_.body_radius_mm);
    if (blob.px_per_mm > ppm_near * tol || blob.px_per_mm < ppm_far / tol) continue;
    double angle = 0.5 * std::atan2(2.0 * c, a - b) * 180.0 / CV_PI;
    if (angle < 0.0) angle += 180.0;
    if (angle >= 180.0) angle -= 180.0;
    blob.angle_deg = angle;
    // Cell (x, y) covers pixels x k .. x k + k - 1: its centre is at x k + (k - 1) / 2.
    blob.centroid = {centroids.at<double>(i, 0) * k + 0.5 * (k - 1),
                     centroids.at<double>(i, 1) * k + 0.5 * (k - 1)};
    out.push_back(blob);
  }
  std::sort(out.begin(), out.end(),
            [](const Blob& x, const Blob& y) { return x.area_px > y.area_px; });
  return out;
}

const BwbTemplate& Detector::Foreshortened(int scale_index,
                                           int angle_index,
                                           double along_scale,
                                           BwbTemplate* out) const {
  const BwbTemplate& side_on = bank_.at(scale_index, angle_index);
  // Fresh buffers: the bank's templates (shared by every camera) must never be drawn into.
  *out = BwbTemplate();
  out->scale_index = side_on.scale_index;
  out->angle_index = side_on.angle_index;
  out->angle_deg = side_on.angle_deg;
  out->px_per_mm = side_on.px_per_mm;
  // Two supersamples per axis and pixel: drawn per blob, and the pattern is already blurred.
  out->image = RenderBwbTemplate(options_.templates.bwb, side_on.px_per_mm, side_on.angle_deg, 2,
                                 &out->mask, along_scale);
  return *out;
}

int Detector::ChuckSide(const cv::Mat& grey, const Blob& blob) const {
  const double th = blob.angle_deg * CV_PI / 180.0;
  const double ux = std::cos(th), uy = std::sin(th);
  // The ends are left out: the chuck's black stripes and the bit lie just beyond the front one.
  const double half_len =
      0.5 * blob.length_px - std::max(0.1 * blob.length_px, 1.0 * options_.segmentation_cell_px);
  const double reach = 0.5 * blob.width_px + options_.handle_reach_widths * blob.width_px;
  const double extent = std::hypot(half_len, reach);
  const cv::Rect box =
      cv::Rect(static_cast<int>(blob.centroid.c - extent),
               static_cast<int>(blob.centroid.r - extent), static_cast<int>(2 * extent) + 1,
               static_cast<int>(2 * extent) + 1) &
      cv::Rect(0, 0, grey.cols, grey.rows);
  // Every other pixel in both directions is plenty for a grip tens of pixels long.
  double sum_along = 0.0;
  int n = 0;
  for (int r = box.y; r < box.y + box.height; r += 2) {
    const uchar* g = grey.ptr<uchar>(r);
    for (int c = box.x; c < box.x + box.width; c += 2) {
      if (g[c] > options_.handle_max_grey) continue;
      const double dc = c - blob.centroid.c, dr = r - blob.centroid.r;
      const double along = dc * ux + dr * uy, across = -dc * uy + dr * ux;
      if (std::abs(along) > half_len || std::abs(across) > reach) continue;
      sum_along += along;
      ++n;
    }
  }
  if (4 * n < options_.handle_min_px) return 0;
  const double mean = sum_along / n;
  if (std::abs(mean) < options_.handle_min_offset * blob.length_px) return 0;
  return mean < 0.0 ? 1 : -1;  // the grip is behind the body's centre: the chuck ahead
}

std::vector<Candidate> Detector::DetectAroundBlobs(const cv::Mat& grey,
                                                   const cv::Mat& body_mask,
                                                   std::optional<double> distance_m,
                                                   const cv::Rect& region) const {
  const double stripe_mm = options_.templates.bwb.stripe_width_mm;
  const int num_angles = bank_.num_angles();
  const double step = options_.templates.angle_step_deg;
  std::vector<Candidate> all;
  cv::Mat scores;
  BwbTemplate oblique;
  for (Blob blob : BodyBlobs(body_mask)) {
    if (options_.handle_cue) blob.chuck_side = ChuckSide(grey, blob);
    // Scale sets: the known distance's, else the nearest ones (in log scale) to the blob's.
    std::vector<int> scales;
    if (distance_m.has_value()) {
      scales.push_back(bank_.ScaleForDistance(*distance_m));
    } else {
      std::vector<std::pair<double, int>> by_distance;
      for (int s = 0; s < bank_.num_scales(); ++s) {
        by_distance.push_back({std::abs(std::log(bank_.px_per_mm(s) / blob.px_per_mm)), s});
      }
      std::sort(by_distance.begin(), by_distance.end());
      for (int j = 0; j < std::min<int>(options_.blob_scales, by_distance.size()); ++j) {
        scales.push_back(by_distance[j].second);
      }
    }
    const int a0 = static_cast<int>(std::lround(blob.angle_deg / step)) % num_angles;
    const double th = blob.angle_deg * CV_PI / 180.0;
    const double ux = std::cos(th), uy = std::sin(th);
    // The body's image is foreshortened along the axis by the view; the chuck's offset from the
    // body's end (1.5 stripe widths in 3D) shrinks with it.
    // The pattern's scale: the known distance's, else the blob's.
    const double ppm = distance_m.has_value() ? bank_.px_per_mm(scales.front()) : blob.px_per_mm;
    // The body's image is foreshortened along the axis by the view (length - width: a tilted
    // cylinder's outline adds about its diameter); the chuck's offset from the body's end, 1.5
    // stripe widths in 3D, shrinks with it. The window spans the offsets from the estimate to
    // the side-on one.
    const double foreshortening =
        std::clamp((blob.length_px - blob.width_px) /
                       (ppm * (options_.body_length_mm - 2.0 * options_.body_radius_mm)),
                   0.2, 1.0);
    const double offset = 1.5 * stripe_mm * ppm;
    const double half = std::max<double>(
        options_.blob_window_min_px,
        0.5 * offset * (1.0 - foreshortening) + options_.blob_window_stripes * stripe_mm * ppm);
    for (const double sign : {1.0, -1.0}) {
      if (blob.chuck_side != 0 && sign != blob.chuck_side) continue;
      const double along = 0.5 * blob.length_px + 0.5 * offset * (1.0 + foreshortening);
      const PixelPoint centre{blob.centroid.c + sign * along * ux,
                              blob.centroid.r + sign * along * uy};
      for (int s : scales) {
        const int side = bank_.side_px(s);
        const int h = side / 2;
        const int hw = static_cast<int>(std::ceil(half));
        cv::Rect window(static_cast<int>(std::lround(centre.c)) - hw - h,
                        static_cast<int>(std::lround(centre.r)) - hw - h, 2 * (hw + h) + 1,
                        2 * (hw + h) + 1);
        window &= region;
        if (window.width < side || window.height < side) continue;
        const cv::Mat image = grey(window);
        const cv::Mat flat =
            options_.min_stddev_grey > 0.0
                ? FlatWindows(image, cv::Size(side, side), options_.min_stddev_grey)
                : cv::Mat();
        PeakOptions one = options_.peaks;
        one.max_peaks = 1;
        one.suppression_radius_px = 0;
        // Side-on templates first; the shortened ones (oblique views) only count where they beat
        // the best side-on score by oblique_margin.
        double best_side_on = -1.0;
        for (const bool shortened : {false, true}) {
          if (shortened && !(foreshortening < options_.foreshortened_below)) continue;
          for (int d = -options_.blob_angle_neighbours; d <= options_.blob_angle_neighbours; ++d) {
            const int a = ((a0 + d) % num_angles + num_angles) % num_angles;
            const BwbTemplate& t =
                shortened ? Foreshortened(s, a, foreshortening, &oblique) : bank_.at(s, a);
            if (options_.blob_masked_ncc) {
              NccMapMasked(image, t.image, t.mask, flat, &scores);
            } else {
              NccMap(image, t.image, flat, &scores);
            }
            for (const NccPeak& p : FindPeaks(scores, one)) {
              if (shortened && p.score <= best_side_on + options_.oblique_margin) continue;
              if (!shortened) best_side_on = std::max(best_side_on, p.score);
              Candidate c;
              c.point = {window.x + h + p.point.c, window.y + h + p.point.r};
              c.score = p.score;
              c.scale_index = s;
              c.px_per_mm = bank_.px_per_mm(s);
              c.angle_index = a;
              c.angle_deg = t.angle_deg;
              all.push_back(c);
            }
          }
        }
      }
    }
  }
  return all;
}

std::vector<Candidate> Detector::Detect(const cv::Mat& grey,
                                        const cv::Mat& body_mask,
                                        std::optional<double> distance_m,
                                        const cv::Rect& search) const {
  if (grey.type() != CV_8UC1) throw std::invalid_argument("Detect: CV_8UC1 grey image");
  const int k = options_.segmentation_cell_px;
  const cv::Size mask_size((grey.cols + k - 1) / k, (grey.rows + k - 1) / k);
  if (!body_mask.empty() && (body_mask.size() != mask_size || body_mask.type() != CV_8UC1)) {
    throw std::invalid_argument("Detect: the body mask is not ColourMask() of this image");
  }
  std::vector<int> scales;
  if (distance_m.has_value()) {
    scales.push_back(bank_.ScaleForDistance(*distance_m));
  } else {
    for (int s = 0; s < bank_.num_scales(); ++s) scales.push_back(s);
  }
  int max_side = 0;
  double max_ppm = 0.0;
  for (int s : scales) {
    max_side = std::max(max_side, bank_.side_px(s));
    max_ppm = std::max(max_ppm, bank_.px_per_mm(s));
  }
  const cv::Rect full(0, 0, grey.cols, grey.rows);
  const cv::Rect region = search.empty() ? full : (search & full);
  PeakOptions peak_options = options_.peaks;
  if (peak_options.suppression_radius_px < 0) {
    peak_options.suppression_radius_px = std::max(
        2, static_cast<int>(std::lround(1.5 * options_.templates.bwb.stripe_width_mm * max_ppm)));
  }
  std::vector<Candidate> all;
  if (!body_mask.empty() && options_.blob_search) {
    all = DetectAroundBlobs(grey, body_mask, distance_m, region);
    // Around a prediction (a small window) the body may be hidden while the chuck is not: then
    // the window is searched like a grey image's.
    if (all.empty() && !search.empty()) {
      all = DetectEverywhere(grey, cv::Mat(), scales, max_side, region, peak_options);
    }
  } else {
    all = DetectEverywhere(grey, body_mask, scales, max_side, region, peak_options);
  }
  return BestSeparated(std::move(all), peak_options);
}

std::vector<Candidate> Detector::DetectEverywhere(const cv::Mat& grey,
                                                  const cv::Mat& body_mask,
                                                  const std::vector<int>& scales,
                                                  int max_side,
                                                  const cv::Rect& region,
                                                  const PeakOptions& peak_options) const {
  const int k = options_.segmentation_cell_px;
  const cv::Size mask_size = body_mask.size();
  // Colour segmentation (chapter 3.2.2): the regions to search, and where a centre may lie.
  std::vector<cv::Rect> rois;
  cv::Mat allowed;  // in region coordinates; empty: everywhere
  if (body_mask.empty()) {
    rois.push_back(region);
  } else {
    // On the mask's cells (segmentation_cell_px pixels a side), then back to pixels.
    cv::Mat labels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(body_mask, labels, stats, centroids, 8, CV_32S);
    std::vector<uchar> keep(n, 0);
    for (int i = 1; i < n; ++i) {
      keep[i] = stats.at<int>(i, cv::CC_STAT_AREA) * k * k >= options_.min_blob_px ? 255 : 0;
    }
    cv::Mat kept(body_mask.size(), CV_8UC1);
    for (int r = 0; r < kept.rows; ++r) {
      const int* l = labels.ptr<int>(r);
      uchar* o = kept.ptr<uchar>(r);
      for (int c = 0; c < kept.cols; ++c) o[c] = keep[l[c]];
    }
    const int d = options_.dilate_px >= 0 ? options_.dilate_px : (max_side + 1) / 2;
    const int dc = (d + k - 1) / k;
    cv::Mat dilated, up;
    cv::dilate(kept, dilated,
               cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * dc + 1, 2 * dc + 1)));
    cv::resize(dilated, up, cv::Size(mask_size.width * k, mask_size.height * k), 0, 0,
               cv::INTER_NEAREST);
    allowed = up(region);
    const int m = cv::connectedComponentsWithStats(dilated, labels, stats, centroids, 8, CV_32S);
    const int h = max_side / 2;
    for (int i = 1; i < m; ++i) {
      cv::Rect r(stats.at<int>(i, cv::CC_STAT_LEFT) * k - h,
                 stats.at<int>(i, cv::CC_STAT_TOP) * k - h,
                 stats.at<int>(i, cv::CC_STAT_WIDTH) * k + 2 * h,
                 stats.at<int>(i, cv::CC_STAT_HEIGHT) * k + 2 * h);
      r &= region;
      if (r.empty()) continue;
      rois.push_back(r);
    }
  }

  std::vector<Candidate> all;
  for (const cv::Rect& roi : rois) {
    const cv::Mat image = grey(roi);
    // Best rho per centre over all templates, with the scale and angle that gave it.
    cv::Mat best(roi.size(), CV_32F, cv::Scalar(-1.0f));
    cv::Mat best_scale(roi.size(), CV_32S, cv::Scalar(0));
    cv::Mat best_angle(roi.size(), CV_32S, cv::Scalar(0));
    // Scale sets with wide stripes: matched at half resolution, each coarse peak then refined
    // at full resolution around twice its position (the coarse-to-fine search).
    std::vector<int> fine;
    std::vector<Candidate> coarse_found;
    cv::Mat half;
    for (int s : scales) {
      const bool coarse = options_.coarse_min_stripe_px > 0.0 &&
                          options_.templates.bwb.stripe_width_mm * bank_.px_per_mm(s) >=
                              options_.coarse_min_stripe_px;
      if (!coarse) {
        fine.push_back(s);
        continue;
      }
      if (half.empty()) cv::pyrDown(image, half);
      cv::Mat cbest(half.size(), CV_32F, cv::Scalar(-1.0f));
      cv::Mat cangle(half.size(), CV_32S, cv::Scalar(0));
      if (!MatchAllAngles(half, coarse_bank_, s, options_.min_stddev_grey, &cbest, nullptr,
                          &cangle)) {
        continue;
      }
      PeakOptions coarse_peaks = peak_options;
      coarse_peaks.max_peaks = 2 * peak_options.max_peaks;
      coarse_peaks.min_score = 0.5 * peak_options.min_score;
      coarse_peaks.suppression_radius_px = std::max(1, peak_options.suppression_radius_px / 2);
      for (const NccPeak& p : FindPeaks(cbest, coarse_peaks)) {
        const int coarse_angle = cangle.at<int>(static_cast<int>(std::lround(p.point.r)),
                                                static_cast<int>(std::lround(p.point.c)));
        const double angle_deg = coarse_bank_.at(s, coarse_angle).angle_deg;
        const int a = static_cast<int>(std::lround(angle_deg / options_.templates.angle_step_deg)) %
                      bank_.num_angles();
        const PixelPoint at{roi.x + 2.0 * p.point.c, roi.y + 2.0 * p.point.r};
        const Candidate c = BestAround(grey, at, s, a, 3, 1, /*masked=*/false);
        if (c.score < peak_options.min_score) continue;
        if (!allowed.empty()) {
          const cv::Point q(static_cast<int>(std::lround(c.point.c)) - region.x,
                            static_cast<int>(std::lround(c.point.r)) - region.y);
          if (!cv::Rect(0, 0, allowed.cols, allowed.rows).contains(q) ||
              allowed.at<uchar>(q) == 0) {
            continue;
          }
        }
        coarse_found.push_back(c);
      }
    }
    all.insert(all.end(), coarse_found.begin(), coarse_found.end());
    for (int s : fine) {
      MatchAllAngles(image, bank_, s, options_.min_stddev_grey, &best, &best_scale, &best_angle);
    }
    if (!allowed.empty()) {
      const cv::Rect in_region(roi.tl() - region.tl(), roi.size());
      best.setTo(-1.0f, allowed(in_region) == 0);
    }
    for (const NccPeak& peak : FindPeaks(best, peak_options)) {
      const int pc = static_cast<int>(std::lround(peak.point.c));
      const int pr = static_cast<int>(std::lround(peak.point.r));
      Candidate c;
      c.point = {roi.x + peak.point.c, roi.y + peak.point.r};
      c.score = peak.score;
      c.scale_index = best_scale.at<int>(pr, pc);
      c.angle_index = best_angle.at<int>(pr, pc);
      c.px_per_mm = bank_.px_per_mm(c.scale_index);
      c.angle_deg = bank_.at(c.scale_index, c.angle_index).angle_deg;
      all.push_back(c);
    }
  }
  return all;
}

std::vector<Candidate> Detector::BestSeparated(std::vector<Candidate> all,
                                               const PeakOptions& peak_options) const {
  // Windows and regions may overlap: suppress again across them (within half the pattern's
  // length at the larger candidate's scale, or the radius asked for), then keep the best K.
  std::sort(all.begin(), all.end(),
            [](const Candidate& a, const Candidate& b) { return a.score > b.score; });
  std::vector<Candidate> out;
  const double stripe_mm = options_.templates.bwb.stripe_width_mm;
  for (const Candidate& c : all) {
    if (c.score < peak_options.min_score) continue;
    bool near = false;
    for (const Candidate& o : out) {
      const double rad = options_.peaks.suppression_radius_px >= 0
                             ? options_.peaks.suppression_radius_px
                             : std::max(2.0, 1.5 * stripe_mm * std::max(o.px_per_mm, c.px_per_mm));
      near = near ||
             (std::abs(o.point.c - c.point.c) <= rad && std::abs(o.point.r - c.point.r) <= rad);
    }
    if (!near) out.push_back(c);
    if (static_cast<int>(out.size()) == peak_options.max_peaks) break;
  }
  return out;
}

Candidate Detector::Verify(const cv::Mat& grey,
                           const PixelPoint& point,
                           int scale_index,
                           int angle_index,
                           int search_radius_px,
                           int angle_neighbours) const {
  if (grey.type() != CV_8UC1) throw std::invalid_argument("Verify: CV_8UC1 grey image");
  return BestAround(grey, point, scale_index, angle_index, search_radius_px, angle_neighbours,
                    /*masked=*/true);
}

Candidate Detector::BestAround(const cv::Mat& grey,
                               const PixelPoint& point,
                               int scale_index,
                               int angle_index,
                               int search_radius_px,
                               int angle_neighbours,
                               bool masked) const {
  Candidate best;
  best.point = point;
  best.scale_index = scale_index;
  best.angle_index = angle_index;
  best.px_per_mm = bank_.px_per_mm(scale_index);
  best.angle_deg = bank_.at(scale_index, angle_index).angle_deg;
  best.score = 0.0;
  const int side = bank_.side_px(scale_index);
  const int h = side / 2;
  const int rad = std::max(0, search_radius_px);
  const cv::Rect window(static_cast<int>(std::lround(point.c)) - h - rad,
                        static_cast<int>(std::lround(point.r)) - h - rad, side + 2 * rad,
                        side + 2 * rad);
  if ((window & cv::Rect(0, 0, grey.cols, grey.rows)) != window) return best;
  const PeakOptions one{1, -1.0, 0, true};
  cv::Mat scores;
  const int n = bank_.num_angles();
  const cv::Mat flat =
      options_.min_stddev_grey > 0.0
          ? FlatWindows(grey(window), cv::Size(side, side), options_.min_stddev_grey)
          : cv::Mat();
  for (int k = -angle_neighbours; k <= angle_neighbours; ++k) {
    const int a = ((angle_index + k) % n + n) % n;
    const BwbTemplate& t = bank_.at(scale_index, a);
    if (masked) {
      NccMapMasked(grey(window), t.image, t.mask, flat, &scores);
    } else {
      NccMap(grey(window), t.image, flat, &scores);
    }
    const std::vector<NccPeak> peaks = FindPeaks(scores, one);
    if (!peaks.empty() && peaks[0].score > best.score) {
      best.score = peaks[0].score;
      best.point = {window.x + h + peaks[0].point.c, window.y + h + peaks[0].point.r};
      best.angle_index = a;
      best.angle_deg = bank_.at(scale_index, a).angle_deg;
    }
  }
  return best;
}

}  // namespace collinear
