# A small project outside uicfit, built against an installed uicfit (tests/cli/package_test.cpp).
cmake_minimum_required(VERSION 3.20)
project(uicfit_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(uicfit 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE uicfit::uicfit)
