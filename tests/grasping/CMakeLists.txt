pilegrasp_add_test(test_grasping SOURCES test_grasping.cpp LIBS pilegrasp_grasping TIMEOUT 120)
# The last test case loads the plugin library from the build tree.
add_dependencies(test_grasping pilegrasp_grasping_plugins)
