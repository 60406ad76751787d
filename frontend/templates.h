// The BWB template bank (chapter 3.2.1, Figure 3.7): synthetic templates of the black-white-black
// stripes around the drill chuck, as the cameras see them at a set of scales spanning the working
// distances, each rotated in steps of 10 degrees. Seen from the side, the striped chuck is a
// rectangle: three stripes of stripe_width_mm each along the chuck's axis, 2 chuck_radius_mm
// across it. Outside that rectangle a template holds the mean of its inside, so those pixels add
// nothing to the NCC numerator (Eq. 2.39): the surroundings of the pattern are not modelled.
// The pattern is symmetric under a half turn, so angles run over [0, 180).
#ifndef COLLINEAR_FRONTEND_TEMPLATES_H_
#define COLLINEAR_FRONTEND_TEMPLATES_H_

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace collinear {

// The physical pattern (a scene parameter of the renderer; these are the defaults).
struct BwbGeometry {
  double stripe_width_mm = 10.0;  // width of each of the three stripes, along the chuck's axis
  double chuck_radius_mm = 20.0;  // chuck radius; the stripes are 2 r long across the axis

  bool Check(std::string* error) const;
};

struct TemplateBankOptions {
  BwbGeometry bwb;
  double focal_length_mm = 5.0;   // f of the cameras (Table 3.1: about 5 mm)
  double pixel_size_mm = 0.0035;  // sensor pixel pitch (the room cameras)
  double min_distance_m = 1.5;    // nearest working distance: the largest scale
  double max_distance_m = 6.0;    // farthest working distance: the smallest scale
  double scale_step = 1.2;        // ratio of consecutive scales (> 1)
  double angle_step_deg = 10.0;   // rotation step (chapter 3: ten degrees); divides 180
  int supersampling = 8;          // samples per pixel and axis when drawing a template

  bool Check(std::string* error) const;
};

struct BwbTemplate {
  cv::Mat image;  // CV_8UC1, square, odd side; the pattern's centre at the middle pixel
  cv::Mat mask;   // CV_8UC1, 255 on the pattern (pixels at least half covered), else 0
  int scale_index = 0;
  int angle_index = 0;
  double angle_deg = 0.0;  // direction of the chuck axis from the +c axis toward +r
  double px_per_mm = 0.0;
};

// Draws the BWB pattern centred in a square of odd side (CV_8UC1; black 0, white 255): the side
// is the smallest that holds the pattern at every angle, so all angles of a scale share it.
// mask, when given, receives BwbTemplate::mask. along_scale in (0, 1] shortens the pattern
// along the axis (a chuck seen obliquely: its stripes foreshortened by the view, its width not).
cv::Mat RenderBwbTemplate(const BwbGeometry& bwb,
                          double px_per_mm,
                          double angle_deg,
                          int supersampling = 8,
                          cv::Mat* mask = nullptr,
                          double along_scale = 1.0);

class TemplateBank {
 public:
  // Throws InputError (field named) when the options are invalid.
  explicit TemplateBank(const TemplateBankOptions& options);

  const TemplateBankOptions& options() const { return options_; }
  int num_scales() const { return static_cast<int>(px_per_mm_.size()); }
  int num_angles() const { return num_angles_; }
  const BwbTemplate& at(int scale_index, int angle_index) const;
  // Image scale of scale set s, pixels per mm of the pattern; scale 0 is the nearest distance.
  double px_per_mm(int scale_index) const { return px_per_mm_[scale_index]; }
  // The distance that scale set s stands for, m: f / (distance pixel_size).
  double DistanceM(int scale_index) const;
  // The scale set nearest (in log scale) to the pattern seen at distance_m; clamped to the range.
  int ScaleForDistance(double distance_m) const;
  // Side of the templates of scale set s, pixels.
  int side_px(int scale_index) const { return templates_[scale_index * num_angles_].image.cols; }

 private:
  TemplateBankOptions options_;
  int num_angles_ = 0;
  std::vector<double> px_per_mm_;
  std::vector<BwbTemplate> templates_;  // scale-major
};

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_TEMPLATES_H_
