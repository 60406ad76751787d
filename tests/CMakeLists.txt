# tests/: shared fixtures (collinear_test_support) and the cross-folder suites.
add_library(collinear_test_support STATIC test_support.cc test_support.h)
target_link_libraries(collinear_test_support PUBLIC collinear::estimation GTest::gtest GTest::gtest_main)
target_compile_definitions(collinear_test_support PUBLIC
  COLLINEAR_SHARED_DATA_DIR="${COLLINEAR_SHARED_DATA_DIR}"
  COLLINEAR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  COLLINEAR_BINARY_DIR="${CMAKE_BINARY_DIR}")
collinear_add_tests(DIR ${CMAKE_CURRENT_SOURCE_DIR} DEPS collinear::apps)
