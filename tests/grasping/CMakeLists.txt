# TBB: the thread-count test limits the pool the filters and the ranker run on.
find_package(TBB REQUIRED)
pilegrasp_add_test(test_grasping SOURCES test_grasping.cpp LIBS pilegrasp_grasping TBB::tbb TIMEOUT 120)
# The last test case loads the plugin library from the build tree.
add_dependencies(test_grasping pilegrasp_grasping_plugins)

# The dust pan of Fig. 8 through the paper's index: a test may link two algorithm libraries
# (plugins never depend on each other); only when the quality component is in this build.
if(TARGET pilegrasp_quality)
  pilegrasp_add_test(test_dust_pan_ranking SOURCES test_dust_pan_ranking.cpp LIBS pilegrasp_grasping pilegrasp_quality TIMEOUT 60)
endif()

# The planner's bounded choice against exhaustive evaluation, through the paper's index plugin.
if(TARGET pilegrasp_quality_plugins)
  pilegrasp_add_test(test_planner_choice SOURCES test_planner_choice.cpp LIBS pilegrasp_grasping TIMEOUT 300)
  add_dependencies(test_planner_choice pilegrasp_quality_plugins)
endif()

# The planner's reuse of unchanged objects' hypotheses (change detection), with stand-in plugins.
pilegrasp_add_test(test_planner_reuse SOURCES test_planner_reuse.cpp LIBS pilegrasp_grasping TIMEOUT 60)

# The grasping library's SSE2 envelope helpers against their scalar formulas (a private header:
# header-only helpers, nothing of the library's own code is linked but its include paths).
pilegrasp_add_test(test_envelope_lanes SOURCES test_envelope_lanes.cpp LIBS pilegrasp_grasping TBB::tbb TIMEOUT 60)

# detail::clearly_valid (the shortcut past GEOSisValid) against GEOS itself (the private
# geos_util.hpp header's deleters call GEOS directly).
find_package(GEOS 3.10 REQUIRED)
pilegrasp_add_test(test_clearly_valid SOURCES test_clearly_valid.cpp LIBS pilegrasp_grasping GEOS::geos_c TIMEOUT 60)
