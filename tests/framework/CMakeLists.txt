# Test plugin libraries (fixtures, not product plugins), each set in its own folder.
function(pilegrasp_test_plugin name dir)
  add_library(${name} MODULE ${ARGN})
  target_link_libraries(${name} PRIVATE pilegrasp::framework)
  set_target_properties(${name} PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/${dir})
  pilegrasp_target_defaults(${name})
endfunction()
pilegrasp_test_plugin(test_plugins good plugins/test_plugins.cpp)
pilegrasp_test_plugin(no_manifest bad plugins/no_manifest.cpp)
pilegrasp_test_plugin(wrong_build_info bad plugins/wrong_build_info.cpp)
pilegrasp_test_plugin(unknown_kind bad plugins/unknown_kind.cpp)
pilegrasp_test_plugin(duplicate dup plugins/duplicate.cpp)

set(_defs TEST_PLUGINS_GOOD="${CMAKE_CURRENT_BINARY_DIR}/good" TEST_PLUGINS_BAD="${CMAKE_CURRENT_BINARY_DIR}/bad"
  TEST_PLUGINS_DUP="${CMAKE_CURRENT_BINARY_DIR}/dup" PILEGRASP_EXE="$<TARGET_FILE:pilegrasp>")

pilegrasp_add_test(test_framework
  SOURCES test_loader.cpp test_config.cpp test_pick_loop.cpp test_safety.cpp test_cli.cpp test_util.cpp test_allocator.cpp
  LIBS Boost::filesystem nlohmann_json::nlohmann_json TBB::tbb TIMEOUT 300)
target_compile_definitions(test_framework PRIVATE ${_defs})
target_include_directories(test_framework PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/plugins)
add_dependencies(test_framework test_plugins no_manifest wrong_build_info unknown_kind duplicate pilegrasp)

# The host's frame readers and segmentation scores (framework/app), compiled into their own test.
pilegrasp_add_test(test_frame_io
  SOURCES test_frame_io.cpp ${PROJECT_SOURCE_DIR}/framework/app/frame_io.cpp ${PROJECT_SOURCE_DIR}/framework/app/segmentation_metrics.cpp
  LIBS yaml-cpp opencv_core opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json TIMEOUT 60)
target_include_directories(test_frame_io PRIVATE ${PROJECT_SOURCE_DIR}/framework/app)

# The plugin template builds out of tree against the installed package and loads in the host.
add_test(NAME test_template_out_of_tree
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DBINARY_DIR=${CMAKE_BINARY_DIR}
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/template_check -P ${CMAKE_CURRENT_SOURCE_DIR}/template_check.cmake)
set_tests_properties(test_template_out_of_tree PROPERTIES TIMEOUT 600)
