// Datasets of the synthetic world (issue 4 §3) and the recorded-dataset frame source.
//
// A dataset folder:
//   dataset.yaml           scene, trajectory, seed, frames, frame_rate_hz, pixel_format, cameras
//   rig.yaml               the cameras (estimation/rig_io.h)
//   <CAM>/NNNNNN.png       per camera, 6-digit frame index from 000000. Mono8 and BayerRG8 are
//                          8-bit grey PNGs (the Bayer mosaic as is, RGGB), RGB8 a colour PNG
//   frames.csv             frame,t_ns
//   truth.csv              frame,X,Y,Z,tip_X,tip_Y,tip_Z,dir_X,dir_Y,dir_Z: the BWB centre (book:
//                          the marker centre), the bit tip (book: the marker centre), the unit bit
//                          direction (book: the cover normal), m
//   truth_2d.csv           frame,camera,c,r,tip_c,tip_r,visible: projections through the rig
//                          (empty when a point does not project); visible = 1 when the BWB centre
//                          (marker) projects into the image and the first surface on its ray is
//                          the striped chuck (the marker), else 0
//   control.csv            point,X,Y,Z of the control targets (fixed)
//   control_observations.csv        camera,point,c,r,sigma_px: true projections of the target
//                          centres seen by each camera (facing it, inside the image, unoccluded in
//                          the empty room)
//   control_observations_noisy.csv  the same with Gaussian noise of sigma_px added
//
// The writer renders into DIR.tmp-<pid> and renames it to DIR at the end: a failed or interrupted
// run leaves no DIR (and never a half-written one).
#ifndef COLLINEAR_FRONTEND_DATASET_H_
#define COLLINEAR_FRONTEND_DATASET_H_

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "estimation/camera.h"
#include "frontend/frame.h"
#include "frontend/renderer.h"
#include "frontend/scene.h"
#include "frontend/trajectory.h"

namespace collinear {

struct DatasetOptions {
  std::string scene_path;         // scene YAML
  std::string output;             // dataset folder to create (must not exist)
  TrajectoryOptions trajectory;
  RenderOptions render;
  double control_noise_px = 0.3;  // sigma of the noisy control observations, pixels
  bool progress = true;           // progress bar on the progress stream

  bool Check(std::string* error) const;
};

struct DatasetSummary {
  int frames = 0;
  int cameras = 0;
  int control_observations = 0;
  int visible_observations = 0;   // truth_2d rows with visible = 1
  double render_s = 0.0;          // wall time of rendering and writing
};

// Renders a dataset. Throws InputError for a bad scene, options or output folder (exists, parent
// missing or not writable) and GeometryError for a trajectory that leaves every camera's view;
// no output folder is left behind in either case.
DatasetSummary WriteDataset(const DatasetOptions& options, std::ostream* progress);

// Calibration imagery: a planar target (chessboard or symmetric circle grid) seen from many
// stations by one camera with known IOP. Writes DIR/images/NNNNNN.png, DIR/calib_truth.yaml
// (camera IOP, image geometry, board, every station's EOP), DIR/rig.yaml (one camera per
// station, named by its image), DIR/board_control.csv (point,X,Y,Z of the inner corners or circle
// centres in the board frame, Z = 0) and DIR/board_observations.csv (camera,point,c,r,sigma_px:
// their true projections). Atomic like WriteDataset.
struct CalibrationOptions {
  std::string rig_path;          // the camera's IOP and image geometry come from this rig
  std::string camera = "CAM0";   // which camera of the rig
  std::string output;
  int stations = 20;             // images
  int board_cols = 9;            // inner corners (chessboard) or circles across, as OpenCV counts
  int board_rows = 6;
  double square_m = 0.04;        // square size / circle spacing, m
  SurfacePattern pattern = SurfacePattern::kChessboard;  // kChessboard or kCircles
  uint64_t seed = 1;
  RenderOptions render;
  bool progress = true;

  bool Check(std::string* error) const;
};
void WriteCalibrationDataset(const CalibrationOptions& options, std::ostream* progress);

// Reads a dataset folder back as synchronized frame sets, in frame order, with the timestamps of
// frames.csv. A missing or unreadable frame file is an InputError naming it, unless
// missing_frame_is_error is false, in which case that camera's slot is FrameStatus::kMissing.
class RecordedDatasetSource : public FrameSource {
 public:
  struct Options {
    bool missing_frame_is_error = true;
    bool loop = false;  // start again at the first frame after the last (index keeps counting)
  };
  // Throws InputError naming the file for a missing or malformed dataset.yaml, rig.yaml or
  // frames.csv.
  explicit RecordedDatasetSource(const std::string& dir);
  RecordedDatasetSource(const std::string& dir, const Options& options);

  std::vector<std::string> CameraNames() const override;
  bool Next(FrameSet* set) override;

  const Rig& rig() const { return rig_; }
  PixelFormat format() const { return format_; }
  double frame_rate_hz() const { return frame_rate_hz_; }
  int64_t num_frames() const { return static_cast<int64_t>(frame_ids_.size()); }
  // Reads frame set number i (0-based row of frames.csv) without moving the cursor.
  void Read(int64_t i, FrameSet* set) const;
  // Moves the cursor so that the next Next() returns row i.
  void Seek(int64_t i);
  // Path of camera k's image of frame row i.
  std::string FramePath(int k, int64_t i) const;

 private:
  std::string dir_;
  Options options_;
  Rig rig_;
  PixelFormat format_ = PixelFormat::kMono8;
  double frame_rate_hz_ = 0.0;
  std::vector<int64_t> frame_ids_;
  std::vector<int64_t> t_ns_;
  int64_t cursor_ = 0;
  int64_t served_ = 0;
};

// Frame file name of a frame index: 6 digits, "000042.png".
std::string FrameFileName(int64_t frame);

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_DATASET_H_
