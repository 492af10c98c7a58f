cmake_minimum_required(VERSION 3.25)
# C is enabled because PCL's VTK config needs MPI::MPI_C (see docs/architecture.md, build notes).
project(pilegrasp VERSION 0.2.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(PILEGRASP_WERROR "Treat warnings as errors" OFF)
option(PILEGRASP_BUILD_TESTS "Build tests" ON)
option(PILEGRASP_BUILD_BENCHMARKS "Build Google Benchmark binaries" ON)
option(PILEGRASP_WITH_PCL "Build the PCL-based parts (geometric segmenter, PCD input)" ON)
# mimalloc serves the executables' allocations (cmake/PilegraspTargets.cmake): the filters'
# reasons and the frames' geometry are allocated on one core and freed on another, where glibc's
# malloc cost the grasp stages 0.1 ms (docs/results.md). Off with a sanitizer, which brings its own.
option(PILEGRASP_MIMALLOC "Link the executables with mimalloc (Debian's libmimalloc-dev)" ON)
if(PILEGRASP_MIMALLOC AND "${CMAKE_CXX_FLAGS} ${CMAKE_EXE_LINKER_FLAGS}" MATCHES "-fsanitize")
  message(STATUS "pilegrasp: a sanitizer build keeps its own allocator (PILEGRASP_MIMALLOC off)")
  set(PILEGRASP_MIMALLOC OFF)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

include(GNUInstallDirs)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(PilegraspTargets)

# Every plugin library lands in one folder of the build tree, which the host searches.
set(PILEGRASP_PLUGIN_BUILD_DIR ${CMAKE_BINARY_DIR}/plugins)
set(PILEGRASP_PLUGIN_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/pilegrasp/plugins)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED COMPONENTS filesystem)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(spdlog REQUIRED)
# oneTBB: the planner samples objects in parallel; the grasping library runs its stages on it too.
find_package(TBB REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
if(PILEGRASP_MIMALLOC)
  find_package(mimalloc REQUIRED)
endif()

add_subdirectory(framework)

# Plugins and drivers: each folder with a CMakeLists.txt is one component.
file(GLOB _plugin_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/plugins/* ${CMAKE_CURRENT_SOURCE_DIR}/drivers/*)
list(SORT _plugin_dirs)
# PILEGRASP_COMPONENTS (a ;-list of folder names) limits the build to some components.
set(PILEGRASP_COMPONENTS "" CACHE STRING "Only build these plugin/driver folders (empty = all)")
foreach(_d IN LISTS _plugin_dirs)
  get_filename_component(_n ${_d} NAME)
  if(PILEGRASP_COMPONENTS AND NOT _n IN_LIST PILEGRASP_COMPONENTS)
    continue()
  endif()
  if(EXISTS ${_d}/CMakeLists.txt)
    add_subdirectory(${_d})
  endif()
endforeach()

install(DIRECTORY configs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/pilegrasp/configs)

if(PILEGRASP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
