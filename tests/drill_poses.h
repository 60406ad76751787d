// Random drill poses in a scene's tracking volume, perturbed image guesses and ideal pixels, for
// the drill measurement's tests (frontend/drill_measure_test.cc, drill_measure_bayer_test.cc).
#ifndef COLLINEAR_TESTS_DRILL_POSES_H_
#define COLLINEAR_TESTS_DRILL_POSES_H_

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <random>

#include "estimation/camera.h"
#include "frontend/drill_measure.h"
#include "frontend/scene.h"

namespace collinear {
namespace testing {

// Centre uniform in the volume, bit tilted 10-80 deg from the vertical (70 % pointing down), any
// azimuth and roll; static (target_end = target).
inline SceneState RandomDrillPose(const Scene& scene, std::mt19937* rng) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  SceneState state;
  const Eigen::Vector3d lo = scene.volume_min, hi = scene.volume_max;
  for (int i = 0; i < 3; ++i) state.target.position[i] = lo[i] + (hi[i] - lo[i]) * uni(*rng);
  const double tilt = (10.0 + 70.0 * uni(*rng)) * M_PI / 180.0;
  const double azimuth = 2 * M_PI * uni(*rng);
  const double down = uni(*rng) < 0.7 ? -1.0 : 1.0;
  state.target.direction = Eigen::Vector3d(std::sin(tilt) * std::cos(azimuth),
                                           std::sin(tilt) * std::sin(azimuth),
                                           down * std::cos(tilt));
  state.target.roll_rad = 2 * M_PI * uni(*rng);
  state.target_end = state.target;
  return state;
}

// The lens-corrected ("ideal") pixel of a distorted one, where the imaged axis is straight.
inline Eigen::Vector2d ToIdeal(const Camera& cam, const PixelPoint& px) {
  const PixelPoint q = cam.PhotoToPixel(cam.CorrectPhoto(cam.PixelToPhoto(px)));
  return Eigen::Vector2d(q.c, q.r);
}

// The guess from the true pose, its centre moved by shift_px in a random direction and its
// direction turned by +-turn_deg; without sin_view unless with_sin_view.
inline DrillImageGuess PerturbedGuess(const Camera& cam, const SceneState& state,
                                      std::mt19937* rng, double shift_px, double turn_deg,
                                      bool with_sin_view) {
  DrillImageGuess guess;
  EXPECT_TRUE(GuessFromPose(cam, state.target.position, state.target.direction, &guess));
  std::uniform_real_distribution<double> uni(0.0, 2 * M_PI);
  const double phi = uni(*rng);
  guess.centre.c += shift_px * std::cos(phi);
  guess.centre.r += shift_px * std::sin(phi);
  const double turn = (uni(*rng) < M_PI ? turn_deg : -turn_deg) * M_PI / 180.0;
  const double dc = guess.dir_c, dr = guess.dir_r;
  guess.dir_c = std::cos(turn) * dc - std::sin(turn) * dr;
  guess.dir_r = std::sin(turn) * dc + std::cos(turn) * dr;
  if (!with_sin_view) guess.sin_view = -1;
  return guess;
}

}  // namespace testing
}  // namespace collinear

#endif  // COLLINEAR_TESTS_DRILL_POSES_H_
