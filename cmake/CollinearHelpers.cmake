# Helpers shared by every folder. One place decides how libraries and tests are built, so that
# no test is compiled without being registered with ctest.

# collinear_add_library(NAME <target> DIR <folder> DEPS <libs...>)
# Every *.cc in DIR that is not a *_test.cc becomes part of the library collinear_<target>,
# aliased collinear::<target>, installed and exported with its headers.
function(collinear_add_library)
  cmake_parse_arguments(ARG "" "NAME;DIR" "DEPS;PRIVATE_DEPS;EXCLUDE" ${ARGN})
  file(GLOB _srcs CONFIGURE_DEPENDS ${ARG_DIR}/*.cc)
  file(GLOB _hdrs CONFIGURE_DEPENDS ${ARG_DIR}/*.h)
  list(FILTER _srcs EXCLUDE REGEX "_test\\.cc$")
  foreach(_ex ${ARG_EXCLUDE})
    list(FILTER _srcs EXCLUDE REGEX "${_ex}")
  endforeach()
  set(_target collinear_${ARG_NAME})
  add_library(${_target} ${_srcs} ${_hdrs})
  add_library(collinear::${ARG_NAME} ALIAS ${_target})
  set_target_properties(${_target} PROPERTIES EXPORT_NAME ${ARG_NAME})
  target_include_directories(${_target} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/collinear>)
  target_link_libraries(${_target} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  install(TARGETS ${_target} EXPORT collinearTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  get_filename_component(_dirname ${ARG_DIR} NAME)
  install(FILES ${_hdrs} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/collinear/${_dirname})
endfunction()

# collinear_add_tests(DIR <folder> DEPS <libs...>)
# Every <name>_test.cc in DIR becomes a GoogleTest executable registered with ctest as <name>.
# Files named *_long_test.cc get the ctest label "long" (accuracy and soak runs, run with
# `ctest -L long`); every other test gets the label "unit". A test that needs the external data
# folder finds it through the COLLINEAR_SHARED_DATA_DIR compile definition.
function(collinear_add_tests)
  cmake_parse_arguments(ARG "" "DIR" "DEPS" ${ARGN})
  if(NOT COLLINEAR_BUILD_TESTS)
    return()
  endif()
  file(GLOB _tests CONFIGURE_DEPENDS ${ARG_DIR}/*_test.cc)
  foreach(_src ${_tests})
    get_filename_component(_name ${_src} NAME_WE)
    add_executable(${_name} ${_src})
    target_link_libraries(${_name} PRIVATE ${ARG_DEPS} collinear_test_support GTest::gtest GTest::gmock)
    set_target_properties(${_name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
    if(_name MATCHES "_long_test$")
      set(_label long)
      set(_timeout 3600)
    else()
      set(_label unit)
      set(_timeout 600)
    endif()
    add_test(NAME ${_name} COMMAND ${_name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(${_name} PROPERTIES LABELS ${_label} TIMEOUT ${_timeout}
      ENVIRONMENT "COLLINEAR_BIN_DIR=${CMAKE_BINARY_DIR}/bin;COLLINEAR_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  endforeach()
endfunction()
