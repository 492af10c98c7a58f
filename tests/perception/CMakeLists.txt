find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
pilegrasp_add_test(test_perception
  SOURCES test_segmentation.cpp test_change_detection.cpp synthetic_scene.cpp
  LIBS pilegrasp_perception opencv_core opencv_imgproc TBB::tbb
  TIMEOUT 120 LABELS perception)

# Real scenes (../shared/data) through the host's readers and the configured plugin, as the CLI
# runs them; skips when the data folder is absent.
pilegrasp_add_test(test_perception_shared_data
  SOURCES test_shared_data.cpp ${PROJECT_SOURCE_DIR}/framework/app/frame_io.cpp
          ${PROJECT_SOURCE_DIR}/framework/app/segmentation_metrics.cpp
  LIBS yaml-cpp opencv_core opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json
  TIMEOUT 120 LABELS perception)
target_include_directories(test_perception_shared_data PRIVATE ${PROJECT_SOURCE_DIR}/framework/app)
add_dependencies(test_perception_shared_data pilegrasp_perception_plugins)
