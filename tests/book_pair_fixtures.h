// The textured book of configs/scenes/stereo.yaml for the rendered-pair tests of tracking from
// geometry (frontend/geometry_tracker_test.cc, geometry_tracker_long_test.cc): Table 4.4's last
// book position, its cover direction, the start of the test motion, a 5 mm motion, a point on
// the cover, and a render of the marker at a position.
#ifndef COLLINEAR_TESTS_BOOK_PAIR_FIXTURES_H_
#define COLLINEAR_TESTS_BOOK_PAIR_FIXTURES_H_

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "frontend/renderer.h"
#include "frontend/scene.h"

namespace collinear {
namespace testing {

// Table 4.4's last book position and the direction of its motion (frontend/trajectory.cc).
inline const Eigen::Vector3d kBookEnd(146.726187, 246.223044, 351.503914);
inline const Eigen::Vector3d kBookCover = Eigen::Vector3d(1.0, -0.12, 0.05).normalized();
inline const Eigen::Vector3d kBookStart =
    kBookEnd - 0.1 * Eigen::Vector3d(0.15, -0.8, 0.55).normalized();
// About 5 mm: 2.5 to 3.5 px in every camera, beyond the patch's linear range at level 0.
inline const Eigen::Vector3d kBookMotion(0.0012, -0.0042, 0.0029);

// The tracked point: on the textured cover, 6 cm from the marker centre (the pose's position),
// clear of the marker, whose sharp quadrant edges the renderer antialiases with 4 x 4 samples
// (coverage steps of 1/16, several grey levels: no image model matches that to 0.01 px).
inline Eigen::Vector3d CoverPoint(const Eigen::Vector3d& marker) {
  TargetPose pose;
  pose.position = marker;
  pose.direction = kBookCover;
  return marker + 0.06 * TargetFrame(pose).col(0) - 0.0005 * kBookCover;
}

// The rig's images with the marker at `marker` (m), facing kBookCover, frame `index` (t = 0.1 s
// per index).
inline std::vector<cv::Mat> RenderBook(Renderer& renderer,
                                       const Eigen::Vector3d& marker,
                                       int64_t index) {
  SceneState state;
  state.t_s = 0.1 * index;
  state.target.position = marker;
  state.target.direction = kBookCover;
  std::vector<cv::Mat> images;
  renderer.Render(state, index, &images);
  return images;
}

}  // namespace testing
}  // namespace collinear

#endif  // COLLINEAR_TESTS_BOOK_PAIR_FIXTURES_H_
