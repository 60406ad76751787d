# A separate project that uses an installed collinear through find_package, as a user would.
cmake_minimum_required(VERSION 3.20)
project(collinear_consumer CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(collinear REQUIRED)
add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE collinear::estimation collinear::frontend)
