cmake_minimum_required(VERSION 3.16)
project(tetlod VERSION 0.1.0 LANGUAGES C CXX)

option(TETLOD_BUILD_TESTS "Build the Catch2 test executables" ON)
option(TETLOD_BUILD_DEMO "Build the tetlod command-line tool" ON)
option(TETLOD_BUILD_BENCH "Build the benchmarks under bench/" ON)
option(TETLOD_SANITIZE "Build with -fsanitize=address,undefined" OFF)
option(TETLOD_WERROR "Treat warnings as errors" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(TetlodHelpers)
include(GNUInstallDirs)

find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)
find_package(zstd QUIET)
find_package(glm REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.2 REQUIRED)
find_package(embree 3.13 REQUIRED)

add_subdirectory(lod)
add_subdirectory(io)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/collision/CMakeLists.txt)
  add_subdirectory(collision)
endif()
if(TETLOD_BUILD_DEMO)
  find_package(CLI11 REQUIRED)
  add_subdirectory(demo)
endif()
if(TETLOD_BUILD_TESTS)
  enable_testing()
  find_package(Catch2 2 REQUIRED)
  add_subdirectory(tests)
endif()
if(TETLOD_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# Install: headers, libraries and a package config that finds the dependencies again.
include(CMakePackageConfigHelpers)
install(EXPORT tetlodTargets NAMESPACE tetlod:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tetlod)
configure_package_config_file(cmake/tetlodConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/tetlodConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tetlod)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/tetlodConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/tetlodConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/tetlodConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tetlod)
