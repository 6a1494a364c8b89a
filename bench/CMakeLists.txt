find_package(benchmark REQUIRED)
add_executable(uicfit_bench bench_main.cpp)
target_link_libraries(uicfit_bench PRIVATE uicfit_core benchmark::benchmark)
target_compile_definitions(uicfit_bench PRIVATE UICFIT_SOURCE_DIR="${CMAKE_SOURCE_DIR}" UICFIT_BINARY="$<TARGET_FILE:uicfit>"
                           UICFIT_BUILD_DIR="${CMAKE_BINARY_DIR}")
add_dependencies(uicfit_bench uicfit)
