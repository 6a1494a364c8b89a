# libFuzzer harnesses (clang only): the readers of measurements (text dialects, HDF5, MAT),
# sidecar sniffing, parameter files and profiles.
add_library(uicfit_fuzz_io STATIC
  ${CMAKE_SOURCE_DIR}/src/common/param_spec.cpp ${CMAKE_SOURCE_DIR}/src/common/plausibility.cpp
  ${CMAKE_SOURCE_DIR}/src/io/measurement.cpp ${CMAKE_SOURCE_DIR}/src/io/dialect.cpp ${CMAKE_SOURCE_DIR}/src/io/units.cpp
  ${CMAKE_SOURCE_DIR}/src/io/binary_data.cpp ${CMAKE_SOURCE_DIR}/src/io/sidecar.cpp
  ${CMAKE_SOURCE_DIR}/src/io/text_file.cpp ${CMAKE_SOURCE_DIR}/src/io/toml_util.cpp
  ${CMAKE_SOURCE_DIR}/src/io/param_file.cpp ${CMAKE_SOURCE_DIR}/src/wagon/parameters.cpp
  ${CMAKE_SOURCE_DIR}/src/contact/profiles.cpp ${CMAKE_SOURCE_DIR}/src/contact/profile_files.cpp)
target_include_directories(uicfit_fuzz_io PUBLIC ${CMAKE_SOURCE_DIR}/src ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(uicfit_fuzz_io PUBLIC Eigen3::Eigen tomlplusplus::tomlplusplus OpenSSL::Crypto hdf5::hdf5_cpp PkgConfig::MATIO)
target_compile_options(uicfit_fuzz_io PUBLIC -fsanitize=fuzzer-no-link,address,undefined)
foreach(h measurement_fuzz param_file_fuzz dialect_fuzz binary_fuzz profile_fuzz)
  add_executable(${h} ${h}.cpp)
  target_link_libraries(${h} PRIVATE uicfit_fuzz_io)
  target_link_options(${h} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
add_executable(mat_fuzz binary_fuzz.cpp)
target_compile_definitions(mat_fuzz PRIVATE UICFIT_FUZZ_MAT=1)
target_link_libraries(mat_fuzz PRIVATE uicfit_fuzz_io)
target_link_options(mat_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
