cmake_minimum_required(VERSION 3.20)
project(uicfit VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

option(UICFIT_TESTS "Build the GoogleTest suite" ON)
option(UICFIT_BENCH "Build the Google Benchmark programs" ON)
option(UICFIT_FUZZ "Build only the libFuzzer harnesses (needs clang)" OFF)
option(UICFIT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(UICFIT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(SUNDIALS 6.4 REQUIRED COMPONENTS cvode nvecserial sunmatrixdense sunlinsoldense)
find_package(tomlplusplus 3.3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
find_path(FCCP_INCLUDE_DIR NAMES libfccp/csv.h REQUIRED)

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

if(UICFIT_FUZZ)
  add_subdirectory(tests/fuzz)
  return()
endif()

file(GLOB UICFIT_LIB_SOURCES CONFIGURE_DEPENDS
     src/common/*.cpp src/friction/*.cpp src/solve/*.cpp src/io/*.cpp
     src/fit/*.cpp src/report/*.cpp src/wagon/*.cpp src/calib/*.cpp src/contact/*.cpp)
add_library(uicfit_core STATIC ${UICFIT_LIB_SOURCES})
target_include_directories(uicfit_core PUBLIC ${CMAKE_SOURCE_DIR}/src
                           ${CMAKE_BINARY_DIR}/generated ${FCCP_INCLUDE_DIR})
target_link_libraries(uicfit_core PUBLIC
  Eigen3::Eigen Ceres::ceres
  SUNDIALS::cvode SUNDIALS::nvecserial SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense
  tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json Threads::Threads OpenSSL::Crypto
  PRIVATE uicfit_warnings)

file(GLOB UICFIT_CLI_SOURCES CONFIGURE_DEPENDS src/cli/*.cpp)
add_executable(uicfit ${UICFIT_CLI_SOURCES})
target_link_libraries(uicfit PRIVATE uicfit_core CLI11::CLI11 uicfit_warnings)

if(UICFIT_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(UICFIT_BENCH)
  add_subdirectory(bench)
endif()
