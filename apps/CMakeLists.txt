# apps/: the `collinear` executable and its subcommands. Thin: flags at the top of each
# *_main.cc, OptionsFromFlags(), then calls into the libraries. Every subcommand lives in the
# library collinear_apps so that tests can run it in-process.
collinear_add_library(NAME apps DIR ${CMAKE_CURRENT_SOURCE_DIR}
  DEPS collinear::frontend collinear::estimation gflags
  EXCLUDE "collinear\\.cc$")
add_executable(collinear collinear.cc)
target_link_libraries(collinear PRIVATE collinear_apps)
install(TARGETS collinear EXPORT collinearTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
collinear_add_tests(DIR ${CMAKE_CURRENT_SOURCE_DIR} DEPS collinear::apps)
