# Simulated work cell on MuJoCo 2.2.2 (Debian libmujoco-dev, headless, no OpenGL).
find_package(mujoco QUIET CONFIG)
if(TARGET mujoco::mujoco)
  set(_pilegrasp_mujoco mujoco::mujoco)
else()
  find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h REQUIRED)
  find_library(MUJOCO_LIBRARY mujoco REQUIRED)
  add_library(pilegrasp_mujoco_imported INTERFACE)
  target_include_directories(pilegrasp_mujoco_imported INTERFACE ${MUJOCO_INCLUDE_DIR})
  target_link_libraries(pilegrasp_mujoco_imported INTERFACE ${MUJOCO_LIBRARY})
  set(_pilegrasp_mujoco pilegrasp_mujoco_imported)
endif()
find_package(Threads REQUIRED)

pilegrasp_add_algorithm_library(pilegrasp_sim
  SOURCES src/ur5_kinematics.cpp src/objects.cpp src/mesh_io.cpp src/world_builder.cpp
          src/sim_cell.cpp src/sim_probe.cpp src/renderer.cpp src/kinect_noise.cpp src/fakenect.cpp src/sim_devices.cpp src/menagerie.cpp
  PRIVATE_LIBS ${_pilegrasp_mujoco} Threads::Threads
  INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/include)

# Default location of the optional menagerie 2F-85 (third-party data, never copied into the repo).
if(DEFINED PILEGRASP_SHARED_DATA_DIR)
  set(_pilegrasp_sim_shared "${PILEGRASP_SHARED_DATA_DIR}")
else()
  set(_pilegrasp_sim_shared "${CMAKE_SOURCE_DIR}/../shared/data")
endif()
target_compile_definitions(pilegrasp_sim PRIVATE PILEGRASP_SIM_SHARED_DATA_DIR="${_pilegrasp_sim_shared}")

pilegrasp_add_plugin(pilegrasp_sim_plugins SOURCES plugin/shim.cpp LIBS pilegrasp_sim)

if(PILEGRASP_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_executable(bench_sim bench/bench_sim.cpp)
    # pilegrasp_perception: BM_PlanTruthMergedPile relabels the segments by the cell's ground truth
    # and footprints them as the segmenter does (a benchmark's dependency, not the cell's).
    target_link_libraries(bench_sim PRIVATE pilegrasp_sim pilegrasp_perception benchmark::benchmark)
    # BM_PlanRenderedPile loads the shipped configs and the plugins of this build.
    target_compile_definitions(bench_sim PRIVATE PILEGRASP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                 PILEGRASP_PLUGIN_BUILD_DIR="${PILEGRASP_PLUGIN_BUILD_DIR}")
    pilegrasp_executable_defaults(bench_sim)
    set_target_properties(bench_sim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
    add_executable(bench_kinematics bench/bench_kinematics.cpp)
    target_link_libraries(bench_kinematics PRIVATE pilegrasp_sim benchmark::benchmark)
    pilegrasp_executable_defaults(bench_kinematics)
    set_target_properties(bench_kinematics PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
  endif()
endif()
