# Common compile flags for every tetlod target.
function(tetlod_set_flags target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wno-missing-field-initializers)
  if(TETLOD_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(TETLOD_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer
      -fno-sanitize-recover=undefined)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

# tetlod_add_module(NAME) creates tetlod_NAME (alias tetlod::NAME) from NAME/src/*.cpp with
# public headers in NAME/include, and adds it to the install export set.
function(tetlod_add_module name)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
  add_library(tetlod_${name} ${sources})
  add_library(tetlod::${name} ALIAS tetlod_${name})
  set_target_properties(tetlod_${name} PROPERTIES EXPORT_NAME ${name} OUTPUT_NAME tetlod_${name})
  target_include_directories(tetlod_${name}
    PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>
    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  tetlod_set_flags(tetlod_${name})
  install(TARGETS tetlod_${name} EXPORT tetlodTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()
