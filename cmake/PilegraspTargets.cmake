# One set of compile flags for every target. No -march: PCL's exported arch flags would
# otherwise change Eigen's struct layout between libraries (docs/architecture.md).
function(pilegrasp_target_defaults target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wno-unused-parameter)
  if(PILEGRASP_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# The same for an executable, which also gets the process's allocator: with PILEGRASP_MIMALLOC,
# mimalloc, linked so that its malloc/free/new/delete serve every library and plugin of the
# process (docs/architecture.md, "Memory allocator"). Only executables: a library that brought
# its own allocator into a host process could see blocks of the other one.
function(pilegrasp_executable_defaults target)
  pilegrasp_target_defaults(${target})
  if(PILEGRASP_MIMALLOC)
    # No --as-needed: the executable calls no mi_* function itself, yet the library must stay
    # among its first dependencies, before libc, for its symbols to be the ones bound.
    target_link_options(${target} PRIVATE "LINKER:--no-as-needed")
    target_link_libraries(${target} PRIVATE mimalloc)
    target_compile_definitions(${target} PRIVATE PILEGRASP_WITH_MIMALLOC=1)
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
