# frontend/: frame sources (GigE via Aravis, recorded datasets, the synthetic renderer), detection,
# Lucas-Kanade tracking, the per-camera state machine. Asks estimation/ for every adjustment.
collinear_add_library(NAME frontend DIR ${CMAKE_CURRENT_SOURCE_DIR}
  DEPS collinear::estimation ${OpenCV_LIBS} PkgConfig::ARAVIS)
target_include_directories(collinear_frontend PUBLIC ${OpenCV_INCLUDE_DIRS})
collinear_add_tests(DIR ${CMAKE_CURRENT_SOURCE_DIR} DEPS collinear::frontend)
