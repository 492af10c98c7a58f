pilegrasp_add_test(test_sim_mujoco SOURCES test_sim.cpp LIBS pilegrasp_sim TIMEOUT 600 LABELS sim)  # 227 s seen at load 14
pilegrasp_add_test(test_sim_probe SOURCES test_probe.cpp LIBS pilegrasp_sim TIMEOUT 180 LABELS sim)
pilegrasp_add_test(test_sim_menagerie SOURCES test_menagerie.cpp LIBS pilegrasp_sim TIMEOUT 120 LABELS sim)

# The menagerie hand through the whole sim_paper pipeline: needs the pipeline's plugin libraries.
set(_sim_pipeline_plugins pilegrasp_sim_plugins pilegrasp_perception_plugins pilegrasp_grasping_plugins pilegrasp_quality_plugins)
set(_sim_have_pipeline TRUE)
foreach(_t IN LISTS _sim_pipeline_plugins)
  if(NOT TARGET ${_t})
    set(_sim_have_pipeline FALSE)
  endif()
endforeach()
if(_sim_have_pipeline)
  pilegrasp_add_test(test_sim_menagerie_pipeline SOURCES test_menagerie_pipeline.cpp TIMEOUT 180 LABELS sim pipeline)
  add_dependencies(test_sim_menagerie_pipeline ${_sim_pipeline_plugins})
endif()

# The simulated Kinect's fakenect dump replayed through the real kinect driver (needs it).
if(TARGET pilegrasp_kinect)
  add_executable(sim_kinect_replay_probe sim_kinect_replay_probe.cpp)
  target_link_libraries(sim_kinect_replay_probe PRIVATE pilegrasp_kinect)
  pilegrasp_executable_defaults(sim_kinect_replay_probe)
  pilegrasp_add_test(test_sim_kinect_replay SOURCES test_kinect_replay.cpp LIBS pilegrasp_sim TIMEOUT 90 LABELS sim)
  target_compile_definitions(test_sim_kinect_replay PRIVATE SIM_KINECT_PROBE="$<TARGET_FILE:sim_kinect_replay_probe>")
  add_dependencies(test_sim_kinect_replay sim_kinect_replay_probe)
endif()
