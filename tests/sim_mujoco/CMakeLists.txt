pilegrasp_add_test(test_sim_mujoco SOURCES test_sim.cpp LIBS pilegrasp_sim TIMEOUT 240 LABELS sim)
pilegrasp_add_test(test_sim_probe SOURCES test_probe.cpp LIBS pilegrasp_sim TIMEOUT 180 LABELS sim)
