# estimation/: camera and rig models, files, LESS solvers, Ceres residuals and problem builders,
# motion from geometry, epipolar geometry. Knows nothing of images or cameras on a network.
collinear_add_library(NAME estimation DIR ${CMAKE_CURRENT_SOURCE_DIR}
  DEPS Eigen3::Eigen Ceres::ceres yaml-cpp Threads::Threads)
collinear_add_tests(DIR ${CMAKE_CURRENT_SOURCE_DIR} DEPS collinear::estimation)
