# libFuzzer harnesses (clang only): the readers of measurements (text dialects, HDF5, MAT),
# sidecar sniffing, parameter files and profiles.
add_library(uicfit_fuzz_io STATIC
  ${CMAKE_SOURCE_DIR}/src/common/param_spec.cpp ${CMAKE_SOURCE_DIR}/src/common/plausibility.cpp
  ${CMAKE_SOURCE_DIR}/src/io/measurement.cpp ${CMAKE_SOURCE_DIR}/src/io/dialect.cpp ${CMAKE_SOURCE_DIR}/src/io/units.cpp
  ${CMAKE_SOURCE_DIR}/src/io/grid.cpp ${CMAKE_SOURCE_DIR}/src/io/sheet_files.cpp ${CMAKE_SOURCE_DIR}/src/io/timestamp.cpp
  ${CMAKE_SOURCE_DIR}/src/io/binary_data.cpp ${CMAKE_SOURCE_DIR}/src/io/sidecar.cpp
  ${CMAKE_SOURCE_DIR}/src/io/text_file.cpp ${CMAKE_SOURCE_DIR}/src/io/toml_util.cpp
  ${CMAKE_SOURCE_DIR}/src/io/param_file.cpp ${CMAKE_SOURCE_DIR}/src/wagon/parameters.cpp
  ${CMAKE_SOURCE_DIR}/src/contact/profiles.cpp ${CMAKE_SOURCE_DIR}/src/contact/profile_files.cpp)
target_include_directories(uicfit_fuzz_io PUBLIC ${CMAKE_SOURCE_DIR}/src ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(uicfit_fuzz_io PUBLIC Eigen3::Eigen tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json OpenSSL::Crypto hdf5::hdf5_cpp PkgConfig::MATIO PkgConfig::LIBZIP EXPAT::EXPAT)
target_compile_options(uicfit_fuzz_io PUBLIC -fsanitize=fuzzer-no-link,address,undefined)
foreach(h measurement_fuzz param_file_fuzz dialect_fuzz binary_fuzz profile_fuzz xlsx_fuzz json_rows_fuzz stamp_fuzz)
  add_executable(${h} ${h}.cpp)
  target_link_libraries(${h} PRIVATE uicfit_fuzz_io)
  target_link_options(${h} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
add_executable(mat_fuzz binary_fuzz.cpp)
target_compile_definitions(mat_fuzz PRIVATE UICFIT_FUZZ_MAT=1)
target_link_libraries(mat_fuzz PRIVATE uicfit_fuzz_io)
target_link_options(mat_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)

# The study-file reader needs most of the library (fit results, load laws, the wagon's schema):
# every library source, instrumented, for its harness alone.
file(GLOB UICFIT_FUZZ_ALL_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_SOURCE_DIR}/src/common/*.cpp ${CMAKE_SOURCE_DIR}/src/friction/*.cpp ${CMAKE_SOURCE_DIR}/src/solve/*.cpp
     ${CMAKE_SOURCE_DIR}/src/io/*.cpp ${CMAKE_SOURCE_DIR}/src/fit/*.cpp ${CMAKE_SOURCE_DIR}/src/report/*.cpp
     ${CMAKE_SOURCE_DIR}/src/wagon/*.cpp ${CMAKE_SOURCE_DIR}/src/calib/*.cpp ${CMAKE_SOURCE_DIR}/src/contact/*.cpp
     ${CMAKE_SOURCE_DIR}/src/study/*.cpp ${CMAKE_SOURCE_DIR}/src/design/*.cpp ${CMAKE_SOURCE_DIR}/src/registry/*.cpp)
add_library(uicfit_fuzz_all STATIC ${UICFIT_FUZZ_ALL_SOURCES})
add_dependencies(uicfit_fuzz_all uicfit_contact_hash)
target_include_directories(uicfit_fuzz_all PUBLIC ${CMAKE_SOURCE_DIR}/src ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(uicfit_fuzz_all PUBLIC Eigen3::Eigen Ceres::ceres SUNDIALS::cvode SUNDIALS::nvecserial
  SUNDIALS::sunmatrixdense tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json Threads::Threads OpenSSL::Crypto
  hdf5::hdf5_cpp PkgConfig::MATIO PkgConfig::LIBZIP EXPAT::EXPAT PkgConfig::SQLITE3 fmt::fmt)
target_compile_options(uicfit_fuzz_all PUBLIC -fsanitize=fuzzer-no-link,address,undefined)
add_executable(study_fuzz study_fuzz.cpp)
add_executable(split_fuzz split_fuzz.cpp)
target_link_libraries(split_fuzz PRIVATE uicfit_fuzz_all)
target_link_options(split_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(study_fuzz PRIVATE uicfit_fuzz_all)
target_link_options(study_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
