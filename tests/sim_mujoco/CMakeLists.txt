pilegrasp_add_test(test_sim_mujoco SOURCES test_sim.cpp LIBS pilegrasp_sim TIMEOUT 240 LABELS sim)
