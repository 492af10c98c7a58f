pilegrasp_add_test(test_grasping SOURCES test_grasping.cpp LIBS pilegrasp_grasping TIMEOUT 120)
