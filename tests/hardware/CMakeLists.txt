# Hardware driver tests against emulators (test fixtures, not product code).
find_package(Threads REQUIRED)
add_library(pilegrasp_hw_emulators STATIC emulators/ur_emulator.cpp)
target_include_directories(pilegrasp_hw_emulators PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pilegrasp_hw_emulators PUBLIC Eigen3::Eigen Threads::Threads)
pilegrasp_target_defaults(pilegrasp_hw_emulators)

if(TARGET pilegrasp_ur5)
  pilegrasp_add_test(test_ur5 SOURCES test_ur5.cpp LIBS pilegrasp_ur5 pilegrasp_hw_emulators TIMEOUT 90 LABELS hardware)
  pilegrasp_add_test(test_ur5_envelope_property SOURCES test_ur5_envelope_property.cpp LIBS pilegrasp_ur5 pilegrasp_hw_emulators TIMEOUT 60 LABELS hardware)
  pilegrasp_add_test(test_ur5_dry_run SOURCES test_ur5_dry_run.cpp LIBS pilegrasp_ur5 pilegrasp_hw_emulators TIMEOUT 30 LABELS hardware)
endif()

add_library(pilegrasp_hw_robotiq_emulators STATIC emulators/robotiq_emulator.cpp)
target_include_directories(pilegrasp_hw_robotiq_emulators PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pilegrasp_hw_robotiq_emulators PUBLIC Threads::Threads util)
pilegrasp_target_defaults(pilegrasp_hw_robotiq_emulators)
if(TARGET pilegrasp_robotiq)
  pilegrasp_add_test(test_robotiq SOURCES test_robotiq.cpp LIBS pilegrasp_robotiq pilegrasp_hw_robotiq_emulators TIMEOUT 60 LABELS hardware)
endif()

if(TARGET pilegrasp_kinect)
  add_executable(kinect_replay_probe kinect_replay_probe.cpp)
  target_link_libraries(kinect_replay_probe PRIVATE pilegrasp_kinect)
  pilegrasp_executable_defaults(kinect_replay_probe)
  add_library(pilegrasp_hw_fakenect STATIC emulators/fakenect_writer.cpp)
  target_include_directories(pilegrasp_hw_fakenect PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(pilegrasp_hw_fakenect PUBLIC pilegrasp_kinect)
  pilegrasp_target_defaults(pilegrasp_hw_fakenect)
  pilegrasp_add_test(test_kinect SOURCES test_kinect.cpp LIBS pilegrasp_kinect pilegrasp_hw_fakenect TIMEOUT 90 LABELS hardware)
  target_compile_definitions(test_kinect PRIVATE KINECT_PROBE="$<TARGET_FILE:kinect_replay_probe>")
  add_dependencies(test_kinect kinect_replay_probe)
endif()

# The host's dry run on the hardware config: needs the host, the paper pipeline's plugins and
# the ur5, robotiq and kinect drivers (the config names them).
if(TARGET pilegrasp_ur5 AND TARGET pilegrasp_robotiq AND TARGET pilegrasp_kinect AND TARGET pilegrasp_perception
   AND TARGET pilegrasp_grasping AND TARGET pilegrasp_quality)
  pilegrasp_add_test(test_run_dry_run SOURCES test_run_dry_run.cpp ${PROJECT_SOURCE_DIR}/tests/perception/synthetic_scene.cpp
                     ${PROJECT_SOURCE_DIR}/tests/framework/test_util.cpp
                     LIBS opencv_core opencv_imgproc opencv_imgcodecs TIMEOUT 120 LABELS hardware)
  target_include_directories(test_run_dry_run PRIVATE ${PROJECT_SOURCE_DIR}/tests/perception ${PROJECT_SOURCE_DIR}/tests/framework)
  target_compile_definitions(test_run_dry_run PRIVATE PILEGRASP_EXE="$<TARGET_FILE:pilegrasp>")
  add_dependencies(test_run_dry_run pilegrasp)
endif()
