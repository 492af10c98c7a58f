configure_file(version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/include/pilegrasp/version.hpp @ONLY)

add_library(pilegrasp_framework SHARED
  src/status.cpp src/parameters.cpp src/plugin.cpp src/interfaces.cpp src/safety.cpp
  src/loader.cpp src/config.cpp src/planner.cpp src/pick_loop.cpp src/host.cpp)
add_library(pilegrasp::framework ALIAS pilegrasp_framework)
set_target_properties(pilegrasp_framework PROPERTIES OUTPUT_NAME pilegrasp_framework
  CXX_VISIBILITY_PRESET default VISIBILITY_INLINES_HIDDEN OFF
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR} EXPORT_NAME framework)
target_include_directories(pilegrasp_framework PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(pilegrasp_framework PUBLIC cxx_std_20)
target_link_libraries(pilegrasp_framework PUBLIC Eigen3::Eigen
  PRIVATE Boost::filesystem ${CMAKE_DL_LIBS} yaml-cpp spdlog::spdlog TBB::tbb)
target_compile_definitions(pilegrasp_framework PRIVATE
  PILEGRASP_BUILD_PLUGIN_DIR="${PILEGRASP_PLUGIN_BUILD_DIR}"
  PILEGRASP_INSTALL_PLUGIN_DIR="${CMAKE_INSTALL_PREFIX}/${PILEGRASP_PLUGIN_INSTALL_DIR}")
pilegrasp_target_defaults(pilegrasp_framework)

# The host executable. Subcommands live one per file in app/ and register themselves.
file(GLOB PILEGRASP_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/app/*.cpp)
add_executable(pilegrasp ${PILEGRASP_APP_SOURCES})
target_link_libraries(pilegrasp PRIVATE pilegrasp::framework CLI11::CLI11 spdlog::spdlog
  nlohmann_json::nlohmann_json yaml-cpp opencv_core opencv_imgproc opencv_imgcodecs)
target_include_directories(pilegrasp PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/app)
set_target_properties(pilegrasp PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin
  INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
pilegrasp_executable_defaults(pilegrasp)

include(CMakePackageConfigHelpers)
install(TARGETS pilegrasp_framework EXPORT pilegraspTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS pilegrasp RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/pilegrasp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/include/pilegrasp/version.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/pilegrasp)
install(EXPORT pilegraspTargets NAMESPACE pilegrasp:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pilegrasp)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/pilegraspConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/pilegraspConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pilegrasp
  PATH_VARS PILEGRASP_PLUGIN_INSTALL_DIR)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/pilegraspConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/pilegraspConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/pilegraspConfigVersion.cmake
  ${PROJECT_SOURCE_DIR}/cmake/PilegraspTargets.cmake DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pilegrasp)
