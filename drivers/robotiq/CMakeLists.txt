find_package(PkgConfig REQUIRED)
pkg_check_modules(MODBUS REQUIRED IMPORTED_TARGET libmodbus)
find_package(Threads REQUIRED)
pilegrasp_add_algorithm_library(pilegrasp_robotiq
  SOURCES src/robotiq.cpp src/rtu_transport.cpp src/urcap_transport.cpp src/gripper_plugin.cpp src/dry_run_transport.cpp
  PRIVATE_LIBS PkgConfig::MODBUS Threads::Threads
  INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/include)
pilegrasp_add_plugin(pilegrasp_plugin_robotiq SOURCES plugin/robotiq_plugin.cpp LIBS pilegrasp_robotiq)
