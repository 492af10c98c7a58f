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
