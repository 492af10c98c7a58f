# Debian ships only libfreenect.pc (-lfreenect); libfreenect_sync is added by hand.
find_package(PkgConfig REQUIRED)
pkg_check_modules(FREENECT REQUIRED IMPORTED_TARGET libfreenect)
find_library(FREENECT_SYNC_LIBRARY freenect_sync REQUIRED)
find_package(Threads REQUIRED)
pilegrasp_add_algorithm_library(pilegrasp_kinect
  SOURCES src/kinect.cpp
  PRIVATE_LIBS ${FREENECT_SYNC_LIBRARY} PkgConfig::FREENECT Threads::Threads
  INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/include)
pilegrasp_add_plugin(pilegrasp_plugin_kinect SOURCES plugin/kinect_plugin.cpp LIBS pilegrasp_kinect)
