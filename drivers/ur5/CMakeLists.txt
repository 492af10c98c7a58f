find_package(Threads REQUIRED)
pilegrasp_add_algorithm_library(pilegrasp_ur5
  SOURCES src/urscript.cpp src/clients.cpp src/controller.cpp src/ur5_arm.cpp
  PUBLIC_LIBS Threads::Threads
  INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/include)
pilegrasp_add_plugin(pilegrasp_plugin_ur5 SOURCES plugin/ur5_plugin.cpp LIBS pilegrasp_ur5)
