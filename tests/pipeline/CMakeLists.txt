# Whole-pipeline tests on the simulated cell, through the plugins (needs the sim, perception,
# grasping and quality plugin libraries of this build).
set(_pipeline_plugins pilegrasp_sim_plugins pilegrasp_perception_plugins pilegrasp_grasping_plugins pilegrasp_quality_plugins)
set(_have_all TRUE)
foreach(_t IN LISTS _pipeline_plugins)
  if(NOT TARGET ${_t})
    set(_have_all FALSE)
  endif()
endforeach()
if(_have_all)
  pilegrasp_add_test(test_pipeline_precondition SOURCES test_precondition.cpp TIMEOUT 300 LABELS sim pipeline)
  add_dependencies(test_pipeline_precondition ${_pipeline_plugins})
  # `pilegrasp plan` as a user runs it, on a rendered frame written by the host's frame writer.
  pilegrasp_add_test(test_plan_cli
    SOURCES test_plan_cli.cpp ${PROJECT_SOURCE_DIR}/framework/app/frame_io.cpp
            ${PROJECT_SOURCE_DIR}/framework/app/segmentation_metrics.cpp ${PROJECT_SOURCE_DIR}/tests/perception/synthetic_scene.cpp
    LIBS yaml-cpp opencv_core opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json
    TIMEOUT 120 LABELS pipeline)
  target_include_directories(test_plan_cli PRIVATE ${PROJECT_SOURCE_DIR}/framework/app ${PROJECT_SOURCE_DIR}/tests/perception)
  add_dependencies(test_plan_cli pilegrasp ${_pipeline_plugins})
else()
  message(STATUS "tests/pipeline: skipped (needs ${_pipeline_plugins})")
endif()
