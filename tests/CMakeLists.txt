find_path(CATCH2_INCLUDE_DIR catch2/catch.hpp REQUIRED)
add_library(pilegrasp_catch_main STATIC catch_main.cpp)
target_include_directories(pilegrasp_catch_main PUBLIC ${CATCH2_INCLUDE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})

# Data shipped beside the repository (../shared/data); tests skip with a message when absent.
set(PILEGRASP_SHARED_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH "Third-party data folder")

# pilegrasp_add_test(NAME SOURCES ... [LIBS ...] [TIMEOUT s] [LABELS ...])
function(pilegrasp_add_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE pilegrasp_catch_main pilegrasp::framework ${ARG_LIBS})
  target_compile_definitions(${name} PRIVATE
    PILEGRASP_SOURCE_DIR="${CMAKE_SOURCE_DIR}" PILEGRASP_BINARY_DIR="${CMAKE_BINARY_DIR}"
    PILEGRASP_SHARED_DATA_DIR="${PILEGRASP_SHARED_DATA_DIR}"
    PILEGRASP_PLUGIN_BUILD_DIR="${PILEGRASP_PLUGIN_BUILD_DIR}")
  pilegrasp_executable_defaults(${name})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES TIMEOUT ${ARG_TIMEOUT})
  if(ARG_LABELS)
    set_tests_properties(${name} PROPERTIES LABELS "${ARG_LABELS}")
  endif()
endfunction()

file(GLOB _test_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT _test_dirs)
foreach(_d IN LISTS _test_dirs)
  get_filename_component(_n ${_d} NAME)
  if(PILEGRASP_COMPONENTS AND NOT _n IN_LIST PILEGRASP_COMPONENTS AND NOT _n STREQUAL "framework")
    continue()
  endif()
  if(IS_DIRECTORY ${_d} AND EXISTS ${_d}/CMakeLists.txt)
    add_subdirectory(${_d})
  endif()
endforeach()
