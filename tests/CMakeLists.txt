# tests/: shared fixtures (collinear_test_support) and the cross-folder suites.
add_library(collinear_test_support STATIC test_support.cc test_support.h)
target_link_libraries(collinear_test_support PUBLIC collinear::estimation GTest::gtest GTest::gtest_main)
target_compile_definitions(collinear_test_support PUBLIC
  COLLINEAR_SHARED_DATA_DIR="${COLLINEAR_SHARED_DATA_DIR}"
  COLLINEAR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  COLLINEAR_BINARY_DIR="${CMAKE_BINARY_DIR}")
collinear_add_tests(DIR ${CMAKE_CURRENT_SOURCE_DIR} DEPS collinear::apps)

# find_package(collinear) from a separate project after cmake --install.
add_test(NAME install_consumer
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(install_consumer PROPERTIES LABELS unit TIMEOUT 300)
