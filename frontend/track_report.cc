#include "frontend/track_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "estimation/csv.h"
#include "estimation/errors.h"
#include "frontend/image_io.h"

namespace collinear {

std::map<int64_t, TruthRecord> ReadTruth(const std::string& path) {
  CsvReader csv(path);
  csv.RequireColumns({"frame", "X", "Y", "Z", "tip_X", "tip_Y", "tip_Z", "dir_X", "dir_Y", "dir_Z"});
  std::map<int64_t, TruthRecord> out;
  while (csv.NextRow()) {
    TruthRecord t;
    t.frame = csv.GetInt("frame");
    t.bwb = {csv.GetDouble("X"), csv.GetDouble("Y"), csv.GetDouble("Z")};
    t.tip = {csv.GetDouble("tip_X"), csv.GetDouble("tip_Y"), csv.GetDouble("tip_Z")};
    t.direction = {csv.GetDouble("dir_X"), csv.GetDouble("dir_Y"), csv.GetDouble("dir_Z")};
    if (!out.emplace(t.frame, t).second) csv.Fail("frame", "frame appears twice");
  }
  return out;
}

namespace {
double PercentileOf(std::vector<double> v, double p) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = p / 100.0 * (v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (pos - lo) * (v[hi] - v[lo]);
}
}  // namespace

Accuracy CompareWithTruth(const std::vector<TrackRecord>& records,
                          const std::map<int64_t, TruthRecord>& truth,
                          bool tip) {
  Accuracy a;
  std::vector<double> norms;
  double sum[3] = {0, 0, 0}, sum2[3] = {0, 0, 0}, nsum2[3] = {0, 0, 0};
  int num_sigma[3] = {0, 0, 0};  // fixes with a sigma on that axis
  for (const TrackRecord& r : records) {
    const auto it = truth.find(r.frame);
    if (it == truth.end()) continue;
    ++a.num_frames;
    if (!r.has_fix || (tip && !r.tip)) continue;
    ++a.num_fixes;
    const Eigen::Vector3d e = tip ? Eigen::Vector3d(*r.tip - it->second.tip)
                                  : Eigen::Vector3d(r.xyz - it->second.bwb);
    norms.push_back(e.norm());
    for (int k = 0; k < 3; ++k) {
      sum[k] += e[k];
      sum2[k] += e[k] * e[k];
      a.axis[k].max_abs_m = std::max(a.axis[k].max_abs_m, std::abs(e[k]));
      // The tip's own covariance (the BWB centre's is 2-3x smaller: the axis' share is missing).
      const double s2 = tip ? (r.tip_covariance ? (*r.tip_covariance)(k, k) : 0.0)
                            : r.covariance(k, k);
      if (s2 > 0.0) {
        nsum2[k] += e[k] * e[k] / s2;
        ++num_sigma[k];
      }
    }
  }
  if (a.num_fixes == 0) return a;
  double total2 = 0.0;
  for (int k = 0; k < 3; ++k) {
    a.axis[k].mean_m = sum[k] / a.num_fixes;
    a.axis[k].rms_m = std::sqrt(sum2[k] / a.num_fixes);
    a.axis[k].normalized_rms =
        num_sigma[k] > 0 ? std::sqrt(nsum2[k] / num_sigma[k]) : std::nan("");
    total2 += sum2[k];
  }
  a.rmse_3d_m = std::sqrt(total2 / a.num_fixes);
  a.max_3d_m = *std::max_element(norms.begin(), norms.end());
  a.median_3d_m = PercentileOf(norms, 50.0);
  return a;
}

double StageTimer::Percentile(const std::string& stage, double p) const {
  const auto it = samples_.find(stage);
  return it == samples_.end() ? std::nan("") : PercentileOf(it->second, p);
}

const char* CameraStageTimes::Name(int stage) {
  static const char* const kNames[kNumStages] = {"camera grey",   "camera pyramid",
                                                 "camera lk",     "camera ncc verify",
                                                 "camera detection", "camera bit direction"};
  return stage >= 0 && stage < kNumStages ? kNames[stage] : "camera ?";
}

void StageTimer::Add(const CameraStageTimes& times) {
  for (int s = 0; s < CameraStageTimes::kNumStages; ++s) {
    if (times.ms[s] >= 0.0) Add(CameraStageTimes::Name(s), times.ms[s]);
  }
}

std::string StageTimer::Table() const {
  std::ostringstream out;
  char line[160];
  std::snprintf(line, sizeof(line), "  %-22s %8s %10s %10s %10s\n", "stage", "n", "median ms",
                "p99 ms", "max ms");
  out << line;
  for (const auto& [stage, v] : samples_) {
    std::snprintf(line, sizeof(line), "  %-22s %8zu %10.3f %10.3f %10.3f\n", stage.c_str(),
                  v.size(), PercentileOf(v, 50), PercentileOf(v, 99),
                  *std::max_element(v.begin(), v.end()));
    out << line;
  }
  return out.str();
}

namespace {
void AccuracyTable(std::ostringstream& out, const char* what, const Accuracy& a) {
  char line[200];
  std::snprintf(line, sizeof(line),
                "%s: %d of %d frames with truth have a result; 3D RMSE %.2f mm, median %.2f mm, "
                "max %.2f mm\n",
                what, a.num_fixes, a.num_frames, a.rmse_3d_m * 1e3, a.median_3d_m * 1e3,
                a.max_3d_m * 1e3);
  out << line;
  std::snprintf(line, sizeof(line), "  %-5s %10s %10s %10s %16s\n", "axis", "mean mm", "rms mm",
                "max mm", "rms(err/sigma)");
  out << line;
  const char* names[3] = {"X", "Y", "Z"};
  for (int k = 0; k < 3; ++k) {
    std::snprintf(line, sizeof(line), "  %-5s %10.3f %10.3f %10.3f %16.3f\n", names[k],
                  a.axis[k].mean_m * 1e3, a.axis[k].rms_m * 1e3, a.axis[k].max_abs_m * 1e3,
                  a.axis[k].normalized_rms);
    out << line;
  }
}
// The records with the smoother's filtered estimates in place of the per-frame ones.
std::vector<TrackRecord> SmoothedRecords(const std::vector<TrackRecord>& records) {
  std::vector<TrackRecord> out;
  out.reserve(records.size());
  for (const TrackRecord& r : records) {
    TrackRecord s;
    s.frame = r.frame;
    s.t_ns = r.t_ns;
    s.has_fix = r.has_smoothed;
    s.xyz = r.smoothed_xyz;
    s.covariance = r.smoothed_covariance;
    out.push_back(s);
  }
  return out;
}

}  // namespace

std::string FormatSmootherComparison(const std::vector<TrackRecord>& records,
                                     const std::map<int64_t, TruthRecord>* truth) {
  std::ostringstream out;
  std::vector<double> solve_ms;
  int estimates = 0;
  for (const TrackRecord& r : records) {
    if (!r.smoother_on) continue;
    solve_ms.push_back(r.smoother_ms);
    estimates += r.has_smoothed;
  }
  if (solve_ms.empty()) return "";
  char line[320];
  std::snprintf(line, sizeof(line),
                "sliding-window smoother: estimate in %d of %zu frame sets; solve time median "
                "%.3f ms, p99 %.3f ms, max %.3f ms\n",
                estimates, solve_ms.size(), PercentileOf(solve_ms, 50), PercentileOf(solve_ms, 99),
                *std::max_element(solve_ms.begin(), solve_ms.end()));
  out << line;
  if (truth == nullptr) return out.str();
  const std::vector<TrackRecord> smoothed = SmoothedRecords(records);
  AccuracyTable(out, "BWB centre, smoother (filtered newest)", CompareWithTruth(smoothed, *truth, false));
  AccuracyTable(out, "BWB centre, per-frame intersection", CompareWithTruth(records, *truth, false));
  // The same frames for both: those where each has a result.
  std::vector<TrackRecord> both_frame, both_smooth;
  for (size_t i = 0; i < records.size(); ++i) {
    if (records[i].has_fix && smoothed[i].has_fix) {
      both_frame.push_back(records[i]);
      both_smooth.push_back(smoothed[i]);
    }
  }
  const Accuracy a = CompareWithTruth(both_smooth, *truth, false);
  const Accuracy b = CompareWithTruth(both_frame, *truth, false);
  if (a.num_fixes > 0) {
    std::snprintf(line, sizeof(line),
                  "on the %d frames where both have a result: 3D RMSE smoother %.3f mm, "
                  "intersection %.3f mm; per axis X %.3f/%.3f, Y %.3f/%.3f, Z %.3f/%.3f mm\n",
                  a.num_fixes, a.rmse_3d_m * 1e3, b.rmse_3d_m * 1e3, a.axis[0].rms_m * 1e3,
                  b.axis[0].rms_m * 1e3, a.axis[1].rms_m * 1e3, b.axis[1].rms_m * 1e3,
                  a.axis[2].rms_m * 1e3, b.axis[2].rms_m * 1e3);
    out << line;
  }
  return out.str();
}

std::string FormatTrackReport(const std::vector<TrackRecord>& records,
                              const std::map<int64_t, TruthRecord>* truth,
                              const StageTimer& timer,
                              double wall_s) {
  std::ostringstream out;
  int fixes = 0;
  std::vector<double> latency, e2e_latency;
  for (const TrackRecord& r : records) {
    fixes += r.has_fix;
    latency.push_back(r.latency_ms);
    if (r.e2e_latency_ms >= 0.0) e2e_latency.push_back(r.e2e_latency_ms);
  }
  char line[200];
  std::snprintf(line, sizeof(line),
                "frame sets: %zu in %.2f s (%.1f per second); 3D fix in %d (%.1f%%)\n",
                records.size(), wall_s, wall_s > 0 ? records.size() / wall_s : 0.0, fixes,
                records.empty() ? 0.0 : 100.0 * fixes / records.size());
  out << line;
  if (!latency.empty()) {
    std::snprintf(line, sizeof(line), "latency frame set -> 3D: median %.2f ms, p99 %.2f ms\n",
                  PercentileOf(latency, 50), PercentileOf(latency, 99));
    out << line;
  }
  if (!e2e_latency.empty()) {
    // A live source: from the trigger, with the transfer and the wait in the queue of sets.
    std::snprintf(line, sizeof(line),
                  "latency trigger -> 3D (end to end, %zu sets): median %.2f ms, p99 %.2f ms\n",
                  e2e_latency.size(), PercentileOf(e2e_latency, 50),
                  PercentileOf(e2e_latency, 99));
    out << line;
  }
  out << "timing per stage:\n" << timer.Table();
  if (truth != nullptr) {
    AccuracyTable(out, "BWB centre", CompareWithTruth(records, *truth, false));
    AccuracyTable(out, "drill-bit tip", CompareWithTruth(records, *truth, true));
  }
  out << FormatSmootherComparison(records, truth);
  return out.str();
}

void PlotTrajectory(const std::string& path,
                    const std::vector<TrackRecord>& records,
                    const std::map<int64_t, TruthRecord>* truth) {
  const int kPanel = 420, kMargin = 30;
  cv::Mat img(kPanel + 2 * kMargin, 3 * kPanel + 4 * kMargin, CV_8UC3, cv::Scalar(255, 255, 255));
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  auto extend = [&](const Eigen::Vector3d& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  };
  for (const TrackRecord& r : records) {
    if (r.has_fix) extend(r.xyz);
  }
  if (truth != nullptr) {
    for (const auto& kv : *truth) extend(kv.second.bwb);
  }
  if (!(lo.x() <= hi.x())) {
    lo.setZero();
    hi.setOnes();
  }
  const double span = std::max((hi - lo).maxCoeff(), 1e-3) * 1.1;
  const Eigen::Vector3d mid = 0.5 * (lo + hi);
  const int axes[3][2] = {{0, 1}, {0, 2}, {1, 2}};
  const char* labels[3] = {"X-Y (plan)", "X-Z", "Y-Z"};
  for (int p = 0; p < 3; ++p) {
    const int ox = kMargin + p * (kPanel + kMargin), oy = kMargin;
    cv::rectangle(img, {ox, oy}, {ox + kPanel, oy + kPanel}, cv::Scalar(0, 0, 0), 1);
    cv::putText(img, labels[p], {ox + 5, oy - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    auto to_px = [&](const Eigen::Vector3d& v) {
      const double u = (v[axes[p][0]] - mid[axes[p][0]]) / span + 0.5;
      const double w = (v[axes[p][1]] - mid[axes[p][1]]) / span + 0.5;
      return cv::Point(ox + static_cast<int>(u * kPanel), oy + kPanel - static_cast<int>(w * kPanel));
    };
    if (truth != nullptr) {
      cv::Point prev(-1, -1);
      for (const auto& kv : *truth) {
        const cv::Point q = to_px(kv.second.bwb);
        if (prev.x >= 0) cv::line(img, prev, q, cv::Scalar(190, 190, 190), 3, cv::LINE_AA);
        prev = q;
      }
    }
    cv::Point prev(-1, -1);
    for (size_t i = 0; i < records.size(); ++i) {
      if (!records[i].has_fix) {
        prev = {-1, -1};
        continue;
      }
      // Colour runs from blue (start) to red (end), as time in Figure 3.15.
      const double t = records.size() > 1 ? static_cast<double>(i) / (records.size() - 1) : 0.0;
      const cv::Scalar colour(255 * (1 - t), 60, 255 * t);
      const cv::Point q = to_px(records[i].xyz);
      if (prev.x >= 0) cv::line(img, prev, q, colour, 1, cv::LINE_AA);
      prev = q;
    }
  }
  char caption[160];
  std::snprintf(caption, sizeof(caption), "span %.3f m per panel; colour = time (blue -> red)%s",
                span, truth ? "; grey = truth" : "");
  cv::putText(img, caption, {kMargin, img.rows - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  WriteImageAtomic(path, img);
}

}  // namespace collinear
