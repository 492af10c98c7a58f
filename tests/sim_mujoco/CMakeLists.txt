pilegrasp_add_test(test_sim_mujoco SOURCES test_sim.cpp LIBS pilegrasp_sim TIMEOUT 240 LABELS sim)
pilegrasp_add_test(test_sim_probe SOURCES test_probe.cpp LIBS pilegrasp_sim TIMEOUT 180 LABELS sim)
pilegrasp_add_test(test_sim_menagerie SOURCES test_menagerie.cpp LIBS pilegrasp_sim TIMEOUT 120 LABELS sim)

# The simulated Kinect's fakenect dump replayed through the real kinect driver (needs it).
if(TARGET pilegrasp_kinect)
  add_executable(sim_kinect_replay_probe sim_kinect_replay_probe.cpp)
  target_link_libraries(sim_kinect_replay_probe PRIVATE pilegrasp_kinect)
  pilegrasp_target_defaults(sim_kinect_replay_probe)
  pilegrasp_add_test(test_sim_kinect_replay SOURCES test_kinect_replay.cpp LIBS pilegrasp_sim TIMEOUT 90 LABELS sim)
  target_compile_definitions(test_sim_kinect_replay PRIVATE SIM_KINECT_PROBE="$<TARGET_FILE:sim_kinect_replay_probe>")
  add_dependencies(test_sim_kinect_replay sim_kinect_replay_probe)
endif()
