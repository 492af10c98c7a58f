pilegrasp_add_test(test_bench
  SOURCES test_bench.cpp ${CMAKE_SOURCE_DIR}/framework/app/bench_metrics.cpp ../framework/test_util.cpp
  LIBS nlohmann_json::nlohmann_json opencv_core opencv_imgcodecs TIMEOUT 300)
target_include_directories(test_bench PRIVATE ${CMAKE_SOURCE_DIR}/framework/app ${CMAKE_SOURCE_DIR}/tests/framework)
target_compile_definitions(test_bench PRIVATE PILEGRASP_EXE="$<TARGET_FILE:pilegrasp>")
add_dependencies(test_bench pilegrasp)
