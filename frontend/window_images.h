// The images a window-restricted detection needs (Detector::Detect with a search rectangle:
// the detection around a predicted position, the refinement's re-search), made for that window
// only instead of for the whole frame: the grey pixels of the window and a template's side
// around it, and the body mask on the cells within reach of the window, grown until every
// body-colour blob touching them is whole. Detect then gives exactly the whole frame's
// candidates (tested in bwb_processor_test), because it reads the grey image only there and
// the mask only through its blobs, each of which puts chuck windows within reach of itself.
// For a 1292 x 964 BayerRG8 frame this replaces a whole-frame demosaicing, grey conversion and
// colour segmentation (several ms) by a few per cent of that.
#ifndef COLLINEAR_FRONTEND_WINDOW_IMAGES_H_
#define COLLINEAR_FRONTEND_WINDOW_IMAGES_H_

#include <opencv2/core.hpp>

#include "frontend/detector.h"
#include "frontend/frame.h"

namespace collinear {

class WindowImages {
 public:
  // Whether window images give Detect the whole frame's result for this detector and frame:
  // colour frames (RGB8, BayerRG8; a grey frame is its own grey image, nothing to save), the
  // blob search without the handle cue (which looks beyond the window), and a frame size that
  // is a whole number of mask cells (Detector::ColourMask's INTER_AREA then averages whole
  // k x k blocks, as it does on an aligned part of the frame).
  static bool Applies(const Detector& detector, const Frame& frame);

  // Makes grey() and mask() for Detect(grey(), mask(), ..., search) on `frame`. Frame-sized
  // buffers, kept between calls (valid only where made). False for an unusable frame.
  bool Make(const Frame& frame, const Detector& detector, const cv::Rect& search);
  // Adds the grey pixels of `rect` (clipped to the frame) to grey(); false for an unusable
  // frame. For a later use of the same frame's grey image elsewhere (CameraFrontend::SetRefined).
  bool AddGrey(const Frame& frame, const cv::Rect& rect);

  const cv::Mat& grey() const { return grey_; }
  const cv::Mat& mask() const { return mask_; }

 private:
  // The frame's RGB pixels of `rect` (even origin for BayerRG8) into *rgb.
  bool RgbOf(const Frame& frame, const cv::Rect& rect, cv::Mat* rgb);
  // The body mask (Detector::ColourMask's values) of the cells `cells` into mask_.
  void MaskCells(const Frame& frame, const Detector& detector, const cv::Rect& cells);

  cv::Mat grey_, mask_, bayer_rgb_, cell_small_, cell_hsv_;
};

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_WINDOW_IMAGES_H_
