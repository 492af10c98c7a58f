# Perception (issue 4): table removal, watershed / depth-cluster segmentation, top-view
# footprints, change detection. OpenCV stays inside the .cpp files.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc)
# PCL for the table-plane RANSAC; only common + sample_consensus (no VTK, unlike pcl_io).
find_package(PCL 1.13 REQUIRED COMPONENTS common sample_consensus)

pilegrasp_add_algorithm_library(pilegrasp_perception
  SOURCES src/table_frame.cpp src/object_extraction.cpp src/watershed.cpp src/depth_clusters.cpp
          src/footprint.cpp src/segmenters.cpp src/frame_difference.cpp
  PRIVATE_LIBS opencv_core opencv_imgproc pcl_common pcl_sample_consensus TBB::tbb
  INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(pilegrasp_perception SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})

pilegrasp_add_plugin(pilegrasp_perception_plugins SOURCES src/plugins.cpp LIBS pilegrasp_perception)

if(PILEGRASP_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  if(benchmark_FOUND AND PILEGRASP_BUILD_TESTS)
    # The benchmark renders its pile with the test scene generator.
    add_executable(bench_perception bench/bench_perception.cpp
      ${PROJECT_SOURCE_DIR}/tests/perception/synthetic_scene.cpp)
    target_include_directories(bench_perception PRIVATE ${PROJECT_SOURCE_DIR}/tests/perception)
    target_link_libraries(bench_perception PRIVATE pilegrasp_perception opencv_core opencv_imgproc benchmark::benchmark)
    set_target_properties(bench_perception PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
    pilegrasp_executable_defaults(bench_perception)
  endif()
endif()
