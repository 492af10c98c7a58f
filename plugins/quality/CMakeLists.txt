# Grasp robustness indices (issue 3): algorithm library + plugin shim + benchmark.
find_library(QHULL_R_LIBRARY qhull_r REQUIRED)
find_path(QHULL_R_INCLUDE_DIR libqhull_r/libqhull_r.h REQUIRED)
find_library(GLPK_LIBRARY glpk REQUIRED)
find_path(GLPK_INCLUDE_DIR glpk.h REQUIRED)

pilegrasp_add_algorithm_library(pilegrasp_quality
  SOURCES src/geometry.cpp src/min_norm.cpp src/qhull_backend.cpp src/fast_hull.cpp src/epa.cpp src/indices.cpp src/ranking.cpp
  PRIVATE_LIBS ${QHULL_R_LIBRARY} ${GLPK_LIBRARY}
  INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(pilegrasp_quality PRIVATE ${QHULL_R_INCLUDE_DIR} ${GLPK_INCLUDE_DIR})

pilegrasp_add_plugin(pilegrasp_quality_plugins SOURCES plugin/quality_plugins.cpp LIBS pilegrasp_quality)
# GCC 12 false positive on std::string assignment from a literal (GCC bug 105329).
target_compile_options(pilegrasp_quality_plugins PRIVATE -Wno-restrict)

if(PILEGRASP_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(bench_quality bench/bench_quality.cpp)
  target_link_libraries(bench_quality PRIVATE pilegrasp_quality benchmark::benchmark)
  target_include_directories(bench_quality PRIVATE ${PROJECT_SOURCE_DIR}/tests/quality)
  set_target_properties(bench_quality PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
  pilegrasp_executable_defaults(bench_quality)
endif()
