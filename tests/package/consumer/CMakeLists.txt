# A simulator-side project that embeds tetlod through its installed CMake package.
cmake_minimum_required(VERSION 3.16)
project(tetlod_consumer CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(tetlod 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE tetlod::io tetlod::lod)
