include(Catch)
# One Catch2 main shared by every test executable (Catch2 v2 is slow to compile).
add_library(tetlod_test_main STATIC support/catch_main.cpp)
target_link_libraries(tetlod_test_main PUBLIC Catch2::Catch2)
tetlod_set_flags(tetlod_test_main)

# Shared checkers and generators used by the tests of every module.
file(GLOB support_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
list(FILTER support_sources EXCLUDE REGEX "catch_main\\.cpp$")
add_library(tetlod_test_support STATIC ${support_sources})
target_include_directories(tetlod_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(tetlod_test_support PUBLIC tetlod::lod tetlod::io Catch2::Catch2)
target_compile_definitions(tetlod_test_support PUBLIC
  TETLOD_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  TETLOD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
tetlod_set_flags(tetlod_test_support)

# tests/<module>/*_test.cpp become one executable per module: tetlod_<module>_tests.
foreach(module lod io collision demo)
  file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_test.cpp)
  if(test_sources)
    add_executable(tetlod_${module}_tests ${test_sources})
    target_link_libraries(tetlod_${module}_tests PRIVATE tetlod_test_main tetlod_test_support
      tetlod::lod tetlod::io)
    if(TARGET tetlod::${module} AND NOT module STREQUAL "demo")
      target_link_libraries(tetlod_${module}_tests PRIVATE tetlod::${module})
    endif()
    tetlod_set_flags(tetlod_${module}_tests)
    # The CLI tests run whole simplifications in child processes (minutes under the
    # sanitizers): a higher cost makes a parallel ctest start them first, not leave one for last.
    if(module STREQUAL "demo")
      set(test_cost 10)
    else()
      set(test_cost 0)
    endif()
    catch_discover_tests(tetlod_${module}_tests TEST_PREFIX "${module}/"
      PROPERTIES ENVIRONMENT "TETLOD_BINARY_DIR=${PROJECT_BINARY_DIR}" COST ${test_cost})
  endif()
endforeach()
if(TARGET tetlod_demo_tests)
  add_dependencies(tetlod_demo_tests tetlod)
  target_compile_definitions(tetlod_demo_tests PRIVATE TETLOD_CLI="$<TARGET_FILE:tetlod>")
endif()

# The installed CMake package works for a consumer (not with sanitizers: the installed static
# libraries would need the sanitizer runtime in the consumer too).
if(NOT TETLOD_SANITIZE)
  add_test(NAME package/find_package_consumer
    COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
      -DWORK_DIR=${PROJECT_BINARY_DIR}/package_test -P ${CMAKE_CURRENT_SOURCE_DIR}/package/package_test.cmake)
endif()
