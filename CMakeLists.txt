cmake_minimum_required(VERSION 3.20)
project(collinear VERSION 0.1.0 LANGUAGES CXX)

# collinear: photogrammetric estimation and real-time multi-camera 3D tracking.
# One library target per top folder (estimation/, frontend/, apps/), exported so that another
# CMake project can find_package(collinear) after cmake --install.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

option(COLLINEAR_BUILD_TESTS "Build the GoogleTest suites" ON)
option(COLLINEAR_BUILD_BENCHMARKS "Build the Google Benchmark suites" ON)
# External data with published answers (BAL, PhotoModeler). Tests that need it skip, saying why,
# when the folder is absent. Never copy these files into the project.
set(COLLINEAR_SHARED_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder of external data sets (bal/, photomodeler/)")

add_compile_options(-Wall -Wextra -Wno-unused-parameter)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres 2.0 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d video highgui videoio)
find_package(yaml-cpp REQUIRED)
find_package(gflags REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ARAVIS REQUIRED IMPORTED_TARGET aravis-0.8)

include(cmake/CollinearHelpers.cmake)
if(COLLINEAR_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()

add_subdirectory(estimation)
add_subdirectory(frontend)
add_subdirectory(apps)
if(COLLINEAR_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(COLLINEAR_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(benchmarks)
endif()

# ---- install / export ----
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(EXPORT collinearTargets NAMESPACE collinear:: FILE collinearTargets.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/collinear)
configure_package_config_file(cmake/collinearConfig.cmake.in
  ${CMAKE_BINARY_DIR}/collinearConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/collinear)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/collinearConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/collinearConfig.cmake
              ${CMAKE_BINARY_DIR}/collinearConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/collinear)
install(DIRECTORY configs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/collinear/configs)
