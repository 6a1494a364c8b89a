find_package(GTest REQUIRED)
set(UICFIT_TEST_TIMEOUT 300 CACHE STRING "per-test timeout in seconds (the sanitizer build needs more)")
include(GoogleTest)

# Every test program is compiled with the same settings, so that one precompiled header (GoogleTest
# and the library's heavy headers) serves them all.
# Test code is compiled at -O1 in the optimised builds: the work it drives runs in the library
# (-O2), and -O1 compiles the test programs' templates about a quarter faster.
function(uicfit_test_settings name)
  target_link_libraries(${name} PRIVATE uicfit_core GTest::gtest GTest::gtest_main)
  target_compile_options(${name} PRIVATE $<$<CONFIG:RelWithDebInfo,Release>:-O1>)
  if(UICFIT_SANITIZE)
    # What the instrumented build must do differently (the study's MPI ranks run without leak detection).
    target_compile_definitions(${name} PRIVATE UICFIT_SANITIZER_BUILD=1)
  endif()
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    UICFIT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    UICFIT_BINARY="$<TARGET_FILE:uicfit>"
    UICFIT_BUILD_DIR="${CMAKE_BINARY_DIR}"
    UICFIT_CMAKE="${CMAKE_COMMAND}")
endfunction()
if(UICFIT_PCH)
  add_library(uicfit_test_pch OBJECT pch.cpp)
  uicfit_test_settings(uicfit_test_pch)
  target_precompile_headers(uicfit_test_pch PRIVATE <gtest/gtest.h> ${UICFIT_PCH_HEADERS})
endif()

# One test program per source folder keeps the build short on two cores. Its tests carry the
# folder's name as their label (ctest -L fit); a program of long statistical studies is labelled
# FOLDER-slow (SLOW), so that ctest -L fit still takes it and -LE slow leaves it out. (One label a
# test: gtest_discover_tests cannot pass a list as a property.)
# A fresh build folder has no measured costs for ctest to order by: COST (default 0) starts a
# program's tests earlier, so that the longest tests do not run alone at the end; the slow
# program's come first.
function(uicfit_test name)
  cmake_parse_arguments(T "SLOW" "COST" "" ${ARGN})
  string(REGEX REPLACE "^test_([a-z]+).*$" "\\1" label ${name})
  set(cost 0)
  if(T_COST)
    set(cost ${T_COST})
  endif()
  if(T_SLOW)
    string(APPEND label "-slow")
    set(cost 100)
  endif()
  add_executable(${name} ${T_UNPARSED_ARGUMENTS})
  uicfit_test_settings(${name})
  if(UICFIT_PCH)
    target_precompile_headers(${name} REUSE_FROM uicfit_test_pch)
  endif()
  # Contact tables are cached in the build tree, so that test programs share them.
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${UICFIT_TEST_TIMEOUT}
                       LABELS ${label} COST ${cost}
                       ENVIRONMENT "UICFIT_CACHE_DIR=${CMAKE_BINARY_DIR}/cache")
endfunction()

file(GLOB IO_TESTS CONFIGURE_DEPENDS io/*.cpp common/*.cpp)
uicfit_test(test_io ${IO_TESTS})
target_link_libraries(test_io PRIVATE hdf5::hdf5_cpp PkgConfig::MATIO)  # the tests write lab files
file(GLOB FRICTION_TESTS CONFIGURE_DEPENDS friction/*.cpp solve/*.cpp)
file(GLOB WAGON_TESTS CONFIGURE_DEPENDS wagon/*.cpp contact/*.cpp)
if(WAGON_TESTS)
  uicfit_test(test_wagon ${WAGON_TESTS})
endif()
uicfit_test(test_friction ${FRICTION_TESTS})
file(GLOB FIT_TESTS CONFIGURE_DEPENDS fit/*.cpp)
list(FILTER FIT_TESTS EXCLUDE REGEX "(coverage|element_fit)_test\\.cpp$")
uicfit_test(test_fit ${FIT_TESTS})
# The statistical studies over seeds: interval coverage, the element choice.
uicfit_test(test_fit_coverage fit/coverage_test.cpp fit/element_fit_test.cpp SLOW)
uicfit_test(test_design design/design_test.cpp)
uicfit_test(test_registry registry/registry_test.cpp)
target_link_libraries(test_registry PRIVATE PkgConfig::SQLITE3)  # the migration test writes a version-1 registry by hand
uicfit_test(test_design_study design/design_study_test.cpp SLOW)
file(GLOB REPORT_TESTS CONFIGURE_DEPENDS report/*.cpp)
if(REPORT_TESTS)
  uicfit_test(test_report ${REPORT_TESTS})
endif()
file(GLOB STUDY_TESTS CONFIGURE_DEPENDS study/*.cpp)
if(STUDY_TESTS)
  uicfit_test(test_study ${STUDY_TESTS})
  add_dependencies(test_study uicfit)
endif()
file(GLOB CALIB_TESTS CONFIGURE_DEPENDS calib/*.cpp)
if(CALIB_TESTS)
  uicfit_test(test_calib ${CALIB_TESTS} COST 10)  # the main job's runs at speed
  add_dependencies(test_calib uicfit)
endif()
file(GLOB CLI_TESTS CONFIGURE_DEPENDS cli/*.cpp)
if(CLI_TESTS)
  uicfit_test(test_cli ${CLI_TESTS} COST 10)  # a measured wheel's 60 s run
  add_dependencies(test_cli uicfit)
endif()

# The Python module through pytest, against the CLI built beside it.
if(UICFIT_PYTHON)
  add_test(NAME Python.module COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set(UICFIT_PYTHON_ENV "PYTHONPATH=${CMAKE_BINARY_DIR}/python;UICFIT_SOURCE_DIR=${CMAKE_SOURCE_DIR};UICFIT_BINARY=$<TARGET_FILE:uicfit>;UICFIT_CACHE_DIR=${CMAKE_BINARY_DIR}/cache")
  if(UICFIT_SANITIZE)
    # The interpreter is not instrumented: the ASan runtime must be loaded first, before the
    # module. Leak checking is off for this process (CPython keeps its objects until exit by
    # design); the module's C++ code is leak-checked through the C++ tests.
    # libstdc++ is preloaded too: ASan resolves its __cxa_throw interceptor when it starts, and the
    # interpreter does not link libstdc++ (without it the first C++ exception aborts).
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so OUTPUT_VARIABLE UICFIT_LIBASAN OUTPUT_STRIP_TRAILING_WHITESPACE)
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libstdc++.so OUTPUT_VARIABLE UICFIT_LIBSTDCXX OUTPUT_STRIP_TRAILING_WHITESPACE)
    list(APPEND UICFIT_PYTHON_ENV "LD_PRELOAD=${UICFIT_LIBASAN}:${UICFIT_LIBSTDCXX}" "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")
  endif()
  set_tests_properties(Python.module PROPERTIES TIMEOUT ${UICFIT_TEST_TIMEOUT} ENVIRONMENT "${UICFIT_PYTHON_ENV}")
endif()

# The report pages in a real browser (headless Chromium driven by Selenium), when the browser,
# its driver and python3-selenium are installed (scripts/setup installs them).
find_program(UICFIT_CHROMIUM chromium)
find_program(UICFIT_CHROMEDRIVER chromedriver)
find_package(Python3 COMPONENTS Interpreter)
if(UICFIT_CHROMIUM AND UICFIT_CHROMEDRIVER AND Python3_Interpreter_FOUND)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import selenium, pytest" RESULT_VARIABLE UICFIT_NO_SELENIUM OUTPUT_QUIET ERROR_QUIET)
  if(UICFIT_NO_SELENIUM EQUAL 0)
    add_test(NAME Browser.pages COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/browser)
    set_tests_properties(Browser.pages PROPERTIES TIMEOUT ${UICFIT_TEST_TIMEOUT} ENVIRONMENT
      "UICFIT_SOURCE_DIR=${CMAKE_SOURCE_DIR};UICFIT_BINARY=$<TARGET_FILE:uicfit>")
  endif()
endif()
if(NOT TEST Browser.pages)
  message(STATUS "uicfit: no chromium, chromedriver or python3-selenium: the browser test of the report pages is not run")
endif()
