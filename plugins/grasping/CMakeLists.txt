# Grasping (issue 5): parallel-line hypotheses, stroke / finger-collision / reachability /
# friction-cone filters, interference ranking. All polygon operations use GEOS's C API
# (geos_c.h, reentrant _r functions), which stays inside the .cpp files. The interference
# ranker's pad-to-boundary distances are CGAL segment-segment distances (Debian 12's GEOS has
# no C++ headers and its C API has no per-segment distance; one GEOSDistance per pad costs
# ~1 us, more than the whole per-pad budget). Only CGAL's header-only Simple_cartesian kernel is
# used, so the library does not take CGAL::CGAL's -frounding-math (which slows all of it).
# The finger-collision filter and the interference ranker share one frame's geometry
# (src/scene_geometry.*): a pad's overlap with an object is decided by envelopes and CGAL
# point-in-polygon / segment distances where those are exact, by GEOS's prepared intersects
# otherwise (detail::apply_finger_collision_filter_reference keeps the all-GEOS filter).
find_package(GEOS 3.10 REQUIRED)
find_package(CGAL REQUIRED)
# oneTBB runs the filters' and the ranker's deterministic per-direction blocks on all cores.
find_package(TBB REQUIRED)
get_target_property(PILEGRASP_CGAL_INCLUDE CGAL::CGAL INTERFACE_INCLUDE_DIRECTORIES)

pilegrasp_add_algorithm_library(pilegrasp_grasping
  SOURCES src/geos_util.cpp src/scene_geometry.cpp src/parallel_lines.cpp src/filters.cpp src/field_of_view.cpp src/interference.cpp
  PRIVATE_LIBS GEOS::geos_c TBB::tbb
  INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/include)

target_include_directories(pilegrasp_grasping SYSTEM PRIVATE ${PILEGRASP_CGAL_INCLUDE})

pilegrasp_add_plugin(pilegrasp_grasping_plugins SOURCES src/plugin_shim.cpp LIBS pilegrasp_grasping)

if(PILEGRASP_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_executable(bench_grasping bench/bench_grasping.cpp)
    target_link_libraries(bench_grasping PRIVATE pilegrasp_grasping benchmark::benchmark)
    target_compile_definitions(bench_grasping PRIVATE PILEGRASP_PLUGIN_BUILD_DIR="${PILEGRASP_PLUGIN_BUILD_DIR}")
    set_target_properties(bench_grasping PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
    pilegrasp_executable_defaults(bench_grasping)
  endif()
endif()
