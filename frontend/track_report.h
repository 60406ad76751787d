// The end-of-run report of the tracker: fix rate, per-stage timing, and, against the synthetic
// truth, 3D RMSE, maximum error and a per-axis table (the dissertation's Figures 3.18/3.23), with
// each reported sigma checked against the scatter it predicts; and the trajectory plot (Figure
// 3.15).
#ifndef COLLINEAR_FRONTEND_TRACK_REPORT_H_
#define COLLINEAR_FRONTEND_TRACK_REPORT_H_

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "frontend/track_output.h"

namespace collinear {

struct TruthRecord {
  int64_t frame = -1;
  Eigen::Vector3d bwb = Eigen::Vector3d::Zero();        // m
  Eigen::Vector3d tip = Eigen::Vector3d::Zero();        // m
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();  // unit
};

// Reads DIR/truth.csv (header frame,X,Y,Z,tip_X,tip_Y,tip_Z,dir_X,dir_Y,dir_Z); InputError with
// file:line:field on bad input.
std::map<int64_t, TruthRecord> ReadTruth(const std::string& path);

struct AxisAccuracy {
  double mean_m = 0.0;     // mean error (bias), m
  double rms_m = 0.0;      // root mean square error, m
  double max_abs_m = 0.0;  // largest |error|, m
  // sqrt(mean((error / reported sigma)^2)): 1 when the sigma is honest.
  double normalized_rms = 0.0;
};

struct Accuracy {
  int num_frames = 0;        // frames with truth
  int num_fixes = 0;         // of those, frames with a fix (and a tip, for the tip)
  double rmse_3d_m = 0.0;
  double max_3d_m = 0.0;
  double median_3d_m = 0.0;
  AxisAccuracy axis[3];
};

// Accuracy of the BWB centre (tip == false) or of the tip (tip == true). normalized_rms divides
// each error by the sigma of what is compared (the tip's by TrackRecord::tip_covariance), over
// the fixes that have one (NaN when none has).
Accuracy CompareWithTruth(const std::vector<TrackRecord>& records,
                          const std::map<int64_t, TruthRecord>& truth,
                          bool tip);

// One camera's stage times in one frame, ms; < 0: the stage did not run. Measured on the
// camera's worker and handed to the tracker's thread with the result (StageTimer is not
// thread-safe).
struct CameraStageTimes {
  enum Stage {
    kGrey,       // grey conversion (tracking: of the region of interest only)
    kPyramid,    // the LK pyramids (tracking)
    kLk,         // pyramidal Lucas-Kanade (tracking)
    kVerify,     // NCC verification (tracking)
    kDetection,  // grey, colour mask and template matching of the whole frame (detection)
    kBit,        // the bit's 2D direction from the body colour around the match (tip input)
    kNumStages
  };
  static const char* Name(int stage);  // "camera grey", "camera pyramid", ...
  double ms[kNumStages] = {-1.0, -1.0, -1.0, -1.0, -1.0, -1.0};
};

// Running per-stage timing, ms.
class StageTimer {
 public:
  void Add(const std::string& stage, double ms) { samples_[stage].push_back(ms); }
  // Every stage of `times` that ran, as one sample each.
  void Add(const CameraStageTimes& times);
  // "stage  median  p99  max" lines.
  std::string Table() const;
  double Percentile(const std::string& stage, double p) const;
  const std::map<std::string, std::vector<double>>& samples() const { return samples_; }

 private:
  std::map<std::string, std::vector<double>> samples_;
};

// The text report.
std::string FormatTrackReport(const std::vector<TrackRecord>& records,
                              const std::map<int64_t, TruthRecord>* truth,
                              const StageTimer& timer,
                              double wall_s);

// When the records carry the sliding-window smoother (TrackRecord::smoother_on): its solve time
// (median, p99, max) and, against the truth when given, its accuracy next to the per-frame
// intersection's (per axis, and on the frames where both have a result); "" otherwise. Part of
// FormatTrackReport.
std::string FormatSmootherComparison(const std::vector<TrackRecord>& records,
                                     const std::map<int64_t, TruthRecord>* truth);

// The trajectory in plan (X-Y) and two elevations (X-Z, Y-Z), colour running with time like
// Figure 3.15, the truth in grey when given; written atomically as PNG.
void PlotTrajectory(const std::string& path,
                    const std::vector<TrackRecord>& records,
                    const std::map<int64_t, TruthRecord>* truth);

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_TRACK_REPORT_H_
