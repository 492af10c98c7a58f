# One set of compile flags for every target. No -march: PCL's exported arch flags would
# otherwise change Eigen's struct layout between libraries (docs/architecture.md).
function(pilegrasp_target_defaults target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wno-unused-parameter)
  if(PILEGRASP_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# pilegrasp_add_plugin(NAME SOURCES... [LIBS ...]) builds a loadable plugin shim.
function(pilegrasp_add_plugin name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_library(${name} MODULE ${ARG_SOURCES})
  if(NOT PILEGRASP_PLUGIN_BUILD_DIR)
    set(PILEGRASP_PLUGIN_BUILD_DIR ${CMAKE_BINARY_DIR}/plugins)
  endif()
  target_link_libraries(${name} PRIVATE pilegrasp::framework ${ARG_LIBS})
  set_target_properties(${name} PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${PILEGRASP_PLUGIN_BUILD_DIR}
    INSTALL_RPATH "$ORIGIN/../..;$ORIGIN")
  pilegrasp_target_defaults(${name})
  install(TARGETS ${name} LIBRARY DESTINATION ${PILEGRASP_PLUGIN_INSTALL_DIR})
endfunction()

# pilegrasp_add_algorithm_library(NAME SOURCES... [LIBS ...]): a normal shared library that
# tests link directly and the plugin shim wraps.
function(pilegrasp_add_algorithm_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_LIBS;PRIVATE_LIBS;INCLUDE" ${ARGN})
  add_library(${name} SHARED ${ARG_SOURCES})
  target_link_libraries(${name} PUBLIC pilegrasp::framework ${ARG_PUBLIC_LIBS} PRIVATE ${ARG_PRIVATE_LIBS})
  if(ARG_INCLUDE)
    target_include_directories(${name} PUBLIC $<BUILD_INTERFACE:${ARG_INCLUDE}>)
  endif()
  set_target_properties(${name} PROPERTIES CXX_VISIBILITY_PRESET default VISIBILITY_INLINES_HIDDEN OFF
    INSTALL_RPATH "$ORIGIN")
  pilegrasp_target_defaults(${name})
  install(TARGETS ${name} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
endfunction()
