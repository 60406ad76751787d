// Epipolar geometry between two calibrated cameras (2.2.10, 2.3.3).
//
// With lens distortion the epipolar "line" of a pixel of camera A is a curve in camera B: the ray
// of A (lens correction applied) sampled at ranges and projected into B through the exact model
// (inverse lens correction included). The vertical line locus is the part of that curve between a
// nearest and a farthest range, given directly or by clipping the ray to a working-volume box.
// The tracker uses DistanceToCurve for correspondence between cameras, with a buffer that it
// widens with the returned range.
//
// For distortion-free cameras (or on ideal, lens-corrected coordinates) the essential and
// fundamental matrices give the same locus as a straight line.
//
// Range: the distance along the unit ray from A's perspective centre, metres.
#ifndef COLLINEAR_ESTIMATION_EPIPOLAR_H_
#define COLLINEAR_ESTIMATION_EPIPOLAR_H_

#include <Eigen/Core>
#include <string>
#include <vector>

#include "estimation/camera.h"

namespace collinear {

struct EpipolarOptions {
  double near_m = 0.1;          // nearest range along the ray of A, m (> 0)
  double far_m = 1000.0;        // farthest range, m (> near_m, may be infinity)
  int initial_samples = 16;     // samples uniform in inverse range before refinement (>= 2)
  double max_segment_px = 1.0;  // refine until neighbouring samples are at most this far apart
                                // in B, pixels (> 0); the chord error is then below 1e-3 px
  // Refinement to max_segment_px only where a segment comes within this many pixels of B's
  // image (>= 0; infinity refines everywhere); elsewhere samples may be farther apart.
  double refine_margin_px = 200.0;
  int max_samples = 100000;  // refinement stops at this many samples (>= initial_samples)

  // False with the name of the bad field in *error.
  bool Check(std::string* error) const;
};

struct EpipolarSample {
  double range_m = 0.0;  // along the ray of A, m
  PixelPoint pixel;      // its projection into B
  // q (Eq. 2.9) in B of dir + base / range_m, the ray's direction plus A's centre relative to B
  // over the range, metres (< 0). Linear in 1/range, it is the homogeneous weight that makes
  // interpolation of the range between samples perspective-correct.
  double q_weight = 0.0;
};

// The curve as polylines ordered by increasing range: a new polyline starts wherever a stretch
// of the ray does not project into B (behind B, outside B's distortion domain). Samples need not
// lie inside B's image (test with Camera::InImage); those within refine_margin_px of it are at
// most max_segment_px apart.
struct EpipolarCurve {
  std::vector<std::vector<EpipolarSample>> pieces;

  bool empty() const { return pieces.empty(); }
  int num_samples() const;
};

// The point at range_m along the ray of camera a through pixel (lens correction applied).
Eigen::Vector3d PointOnRay(const Camera& a, const PixelPoint& pixel, double range_m);

// The epipolar curve in b of pixel_a in a, between options.near_m and options.far_m, restricted
// to the stretch of the ray that can project into b (in front of it, inside its distortion
// domain); empty when there is none. Throws
// InputError when the options fail Check(), GeometryError when a or b lacks image geometry.
EpipolarCurve ComputeEpipolarCurve(const Camera& a,
                                   const PixelPoint& pixel_a,
                                   const Camera& b,
                                   const EpipolarOptions& options = EpipolarOptions());

// An axis-aligned box in the object frame, m.
struct WorkingVolume {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
};

// The ranges where the ray of a through pixel_a is inside the box (slab method), clipped to
// ranges >= 0. False when the ray misses the box.
bool RayRangeInVolume(const Camera& a,
                      const PixelPoint& pixel_a,
                      const WorkingVolume& volume,
                      double* near_m,
                      double* far_m);

// The vertical line locus: the curve between near_m and far_m (options' own near/far ignored).
EpipolarCurve VerticalLineLocus(const Camera& a,
                                const PixelPoint& pixel_a,
                                const Camera& b,
                                double near_m,
                                double far_m,
                                const EpipolarOptions& options = EpipolarOptions());
// The same with near/far from the part of the ray inside the volume; empty when it misses.
EpipolarCurve VerticalLineLocus(const Camera& a,
                                const PixelPoint& pixel_a,
                                const Camera& b,
                                const WorkingVolume& volume,
                                const EpipolarOptions& options = EpipolarOptions());

struct EpipolarDistance {
  bool valid = false;        // false for an empty curve
  double distance_px = 0.0;  // from the pixel to the nearest point of the curve, pixels
  double range_m = 0.0;      // range along the ray of A of that nearest point (interpolated)
  PixelPoint closest;        // the nearest point of the curve
};

// Distance in b from pixel_b to the curve (its polylines).
EpipolarDistance DistanceToCurve(const EpipolarCurve& curve, const PixelPoint& pixel_b);

// Distortion-free epipolar geometry. With v = (x - xo, y - yo, -f) the photo-frame direction of
// an ideal photo point (x, y) (mm), corresponding rays satisfy v_b^T E v_a = 0 with
// E = M_b [C_b - C_a]_x M_a^T (coplanarity of the base and the two rays).
Eigen::Matrix3d EssentialMatrix(const Camera& a, const Camera& b);
// For homogeneous ideal photo coordinates (x, y, 1), mm: u_b^T F u_a = 0.
Eigen::Matrix3d FundamentalMatrixPhoto(const Camera& a, const Camera& b);
// For homogeneous pixel coordinates (c, r, 1) of cameras without distortion (or of pixels that
// were lens-corrected: PhotoToPixel(CorrectPhoto(PixelToPhoto(p)))). Requires image geometry.
Eigen::Matrix3d FundamentalMatrix(const Camera& a, const Camera& b);
// Distance (in b's units) of point_b from the line f * (point_a, 1).
double EpipolarLineDistance(const Eigen::Matrix3d& f,
                            const Eigen::Vector2d& point_a,
                            const Eigen::Vector2d& point_b);

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_EPIPOLAR_H_
