cmake_minimum_required(VERSION 3.20)
project(uicfit VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

# Debug information: line tables only (-g1) unless asked for in full. Full -g doubled the compile
# time of the Jet-heavy translation units (src/fit/uncertainty.cpp: 34 s -> 19 s) and wrote 35 MB
# object files; line tables still give backtraces and sanitizer reports with file and line.
option(UICFIT_FULL_DEBUG_INFO "full debug information (-g) in RelWithDebInfo builds (default: -g1, line tables)" OFF)
if(NOT UICFIT_FULL_DEBUG_INFO)
  string(REGEX REPLACE "(^| )-g( |$)" "\\1-g1\\2" CMAKE_CXX_FLAGS_RELWITHDEBINFO "${CMAKE_CXX_FLAGS_RELWITHDEBINFO}")
endif()
# Precompiled headers for the heavy, stable headers (Eigen, nlohmann::json, the standard library),
# which about half the translation units include; off for the fuzz and sanitizer builds' clang.
option(UICFIT_PCH "precompile the heavy third-party headers" ON)

option(UICFIT_TESTS "Build the GoogleTest suite" ON)
option(UICFIT_BENCH "Build the Google Benchmark programs" ON)
option(UICFIT_FUZZ "Build only the libFuzzer harnesses (needs clang)" OFF)
option(UICFIT_PYTHON "Build the Python module (pybind11)" ON)
option(UICFIT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(UICFIT_TSAN "Build with ThreadSanitizer (scripts/tsan)" OFF)
if(UICFIT_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
if(UICFIT_SANITIZE)
  # -O1, as the AddressSanitizer documentation advises: the Debug build's -O0 left the Jet and
  # Eigen templates so slow under instrumentation that the whole suite took 70 to 80 minutes.
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -O1)
  add_link_options(-fsanitize=address,undefined)
  # Under ASan, Eigen stops trusting glibc's 16-byte malloc alignment and allocates with its own
  # offset scheme, while Debian's libceres (not instrumented) frees the same Eigen objects with
  # plain free(): ASan reported that bad-free in ceres::Covariance's dense SVD. Eigen is told
  # that malloc is aligned, as in every other build; its debug assert checks each allocation.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(SUNDIALS 6.4 REQUIRED COMPONENTS cvode nvecserial sunmatrixdense)
find_package(tomlplusplus 3.3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
find_package(fmt REQUIRED)  # {fmt}: the one number formatter of every printed value (src/common/format.cpp)
# Lab files: HDF5's C++ API (the serial build; Debian also ships Open MPI's) and matio for
# MATLAB v5 / v7.3 MAT-files (no CMake package: pkg-config).
set(HDF5_PREFER_PARALLEL FALSE)
find_package(HDF5 REQUIRED COMPONENTS CXX)
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
# Spreadsheets (.xlsx, a zip of XML parts): libzip opens the archive, expat parses the parts
# (a streaming parser: a sheet of a million cells is never held as a tree).
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
find_package(EXPAT REQUIRED)
# The registry of fits: an embedded SQLite database (its C API; src/registry).
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)

# The git commit is stamped into every file uicfit writes (provenance).
execute_process(COMMAND git rev-parse --short=12 HEAD
                WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                OUTPUT_VARIABLE UICFIT_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET)
if(NOT UICFIT_GIT_COMMIT)
  set(UICFIT_GIT_COMMIT "unknown")
endif()
configure_file(src/common/version.hpp.in ${CMAKE_BINARY_DIR}/generated/uicfit/version.hpp @ONLY)

add_library(uicfit_warnings INTERFACE)
target_compile_options(uicfit_warnings INTERFACE -Wall -Wextra -Wpedantic)

# The contact table's cache key carries the SHA-256 of the code that makes a table (src/contact),
# regenerated whenever one of those files changes: a stale cached table cannot pass for a new one.
file(GLOB UICFIT_CONTACT_SOURCES CONFIGURE_DEPENDS src/contact/*.cpp src/contact/*.hpp)
list(SORT UICFIT_CONTACT_SOURCES)
string(REPLACE ";" "|" UICFIT_CONTACT_SOURCE_LIST "${UICFIT_CONTACT_SOURCES}")
set(UICFIT_CONTACT_HASH ${CMAKE_BINARY_DIR}/generated/uicfit/contact_code_hash.hpp)
add_custom_command(OUTPUT ${UICFIT_CONTACT_HASH}
  COMMAND ${CMAKE_COMMAND} "-DSOURCES=${UICFIT_CONTACT_SOURCE_LIST}" -DOUT=${UICFIT_CONTACT_HASH} -P ${CMAKE_SOURCE_DIR}/cmake/contact_hash.cmake
  DEPENDS ${UICFIT_CONTACT_SOURCES} ${CMAKE_SOURCE_DIR}/cmake/contact_hash.cmake
  COMMENT "hashing the contact table's sources" VERBATIM)
add_custom_target(uicfit_contact_hash DEPENDS ${UICFIT_CONTACT_HASH})  # for targets in other folders
if(UICFIT_FUZZ)
  add_subdirectory(tests/fuzz)
  return()
endif()

file(GLOB UICFIT_LIB_SOURCES CONFIGURE_DEPENDS
     src/common/*.cpp src/friction/*.cpp src/solve/*.cpp src/io/*.cpp
     src/fit/*.cpp src/report/*.cpp src/wagon/*.cpp src/calib/*.cpp src/contact/*.cpp src/study/*.cpp src/design/*.cpp
     src/registry/*.cpp)
add_library(uicfit_core STATIC ${UICFIT_LIB_SOURCES})
add_library(uicfit::uicfit ALIAS uicfit_core)
target_sources(uicfit_core PRIVATE ${UICFIT_CONTACT_HASH})
set_target_properties(uicfit_core PROPERTIES EXPORT_NAME uicfit OUTPUT_NAME uicfit)
# Installed, the headers sit under include/uicfit/<folder>/ (one public root: #include
# <uicfit/fit/fit.hpp>); include/uicfit is on the path too, for the headers' own includes.
target_include_directories(uicfit_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/src> $<BUILD_INTERFACE:${CMAKE_BINARY_DIR}/generated>
  $<INSTALL_INTERFACE:include> $<INSTALL_INTERFACE:include/uicfit>)
target_link_libraries(uicfit_core PUBLIC
  Eigen3::Eigen Ceres::ceres
  SUNDIALS::cvode SUNDIALS::nvecserial SUNDIALS::sunmatrixdense
  tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json Threads::Threads OpenSSL::Crypto)
target_link_libraries(uicfit_core PRIVATE hdf5::hdf5_cpp PkgConfig::MATIO PkgConfig::LIBZIP EXPAT::EXPAT PkgConfig::SQLITE3 fmt::fmt)
target_compile_options(uicfit_core PRIVATE -Wall -Wextra -Wpedantic)
if(UICFIT_SANITIZE)
  # An instrumented library needs the sanitizer runtime in whatever links it, the installed
  # package's consumers too.
  target_link_options(uicfit_core INTERFACE -fsanitize=address,undefined)
endif()
set_target_properties(uicfit_core PROPERTIES POSITION_INDEPENDENT_CODE ON)  # linked into the Python module
set(UICFIT_PCH_HEADERS <Eigen/Dense> <nlohmann/json.hpp> <algorithm> <cmath> <filesystem> <functional> <map>
    <optional> <span> <sstream> <string> <vector>)
if(UICFIT_PCH)
  target_precompile_headers(uicfit_core PRIVATE ${UICFIT_PCH_HEADERS})
endif()

file(GLOB UICFIT_CLI_SOURCES CONFIGURE_DEPENDS src/cli/*.cpp)
add_executable(uicfit ${UICFIT_CLI_SOURCES})
# CLI11 2.1 is header-only and every file that includes it compiles its validators and option
# machinery anew (6 s at -O2 per file, ten files): the command is built in two unity batches.
set_target_properties(uicfit PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 6)
target_link_libraries(uicfit PRIVATE uicfit_core CLI11::CLI11 uicfit_warnings)
# Studies beyond one machine: the same binary under mpirun spreads samples over ranks. MPI is
# linked into the command only (the library and the Python module stay MPI-free).
option(UICFIT_MPI "build the MPI engine of 'uicfit study' (Open MPI)" ON)
if(UICFIT_MPI)
  find_package(MPI REQUIRED COMPONENTS CXX)
  target_link_libraries(uicfit PRIVATE MPI::MPI_CXX)
  target_compile_definitions(uicfit PRIVATE UICFIT_HAVE_MPI=1)
endif()

# The C++ package: cmake --install puts the library, the headers, the uicfit command and
# uicfitConfig.cmake into the prefix; find_package(uicfit 0.1) then gives uicfit::uicfit.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS uicfit_core EXPORT uicfitTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS uicfit RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY src/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/uicfit FILES_MATCHING PATTERN "*.hpp" PATTERN "cli" EXCLUDE)
install(FILES ${CMAKE_BINARY_DIR}/generated/uicfit/version.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/uicfit)
install(EXPORT uicfitTargets NAMESPACE uicfit:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/uicfit)
configure_package_config_file(cmake/uicfitConfig.cmake.in ${CMAKE_BINARY_DIR}/uicfitConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/uicfit)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/uicfitConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/uicfitConfig.cmake ${CMAKE_BINARY_DIR}/uicfitConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/uicfit)

# The Python module: build/python/uicfit (importable from the build tree with PYTHONPATH), and
# installed into <prefix>/lib/python3/dist-packages/uicfit.
if(UICFIT_PYTHON)
  # The Debian interpreter, whose numpy and pytest scripts/setup installs (not whatever python3
  # comes first on PATH, e.g. a pyenv shim).
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
  pybind11_add_module(_uicfit src/python/module.cpp)
  target_link_libraries(_uicfit PRIVATE uicfit_core)
  set_target_properties(_uicfit PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/uicfit)
  configure_file(src/python/__init__.py ${CMAKE_BINARY_DIR}/python/uicfit/__init__.py COPYONLY)
  install(TARGETS _uicfit LIBRARY DESTINATION lib/python3/dist-packages/uicfit)
  install(FILES src/python/__init__.py DESTINATION lib/python3/dist-packages/uicfit)
endif()

if(UICFIT_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(UICFIT_BENCH)
  add_subdirectory(bench)
endif()
