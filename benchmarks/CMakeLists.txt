# benchmarks/: Google Benchmark suites (BM_ names). Every bench_*.cc becomes one executable in
# <build>/bin. Results, commands and the machine are recorded in benchmarks/README.md.
file(GLOB _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cc)
foreach(_src ${_benches})
  get_filename_component(_name ${_src} NAME_WE)
  add_executable(${_name} ${_src})
  target_link_libraries(${_name} PRIVATE collinear::apps benchmark::benchmark)
  # The external data folder, one setting for tests and benchmarks alike.
  target_compile_definitions(${_name} PRIVATE
    COLLINEAR_SHARED_DATA_DIR="${COLLINEAR_SHARED_DATA_DIR}")
endforeach()
