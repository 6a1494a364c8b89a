# libFuzzer harnesses (clang only): the readers of measurements and parameter files.
add_library(uicfit_fuzz_io STATIC
  ${CMAKE_SOURCE_DIR}/src/common/param_spec.cpp ${CMAKE_SOURCE_DIR}/src/io/measurement.cpp
  ${CMAKE_SOURCE_DIR}/src/io/text_file.cpp ${CMAKE_SOURCE_DIR}/src/io/toml_util.cpp
  ${CMAKE_SOURCE_DIR}/src/io/param_file.cpp ${CMAKE_SOURCE_DIR}/src/wagon/parameters.cpp)
target_include_directories(uicfit_fuzz_io PUBLIC ${CMAKE_SOURCE_DIR}/src ${CMAKE_BINARY_DIR}/generated ${FCCP_INCLUDE_DIR})
target_link_libraries(uicfit_fuzz_io PUBLIC Eigen3::Eigen tomlplusplus::tomlplusplus OpenSSL::Crypto)
target_compile_options(uicfit_fuzz_io PUBLIC -fsanitize=fuzzer-no-link,address,undefined)
foreach(h measurement_fuzz param_file_fuzz)
  add_executable(${h} ${h}.cpp)
  target_link_libraries(${h} PRIVATE uicfit_fuzz_io)
  target_link_options(${h} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
