pilegrasp_add_test(test_quality_golden SOURCES test_golden.cpp LIBS pilegrasp_quality TIMEOUT 120)
pilegrasp_add_test(test_quality_properties SOURCES test_properties.cpp LIBS pilegrasp_quality TIMEOUT 120)
# The 1000-grasp equivalence run costs minutes of Qhull time: ctest runs a 60-grasp sample
# (label "quality"); the full run is the "long"-labelled entry (ctest -L long).
pilegrasp_add_test(test_quality_fast_vs_reference SOURCES test_fast_vs_reference.cpp LIBS pilegrasp_quality TIMEOUT 170)
set_tests_properties(test_quality_fast_vs_reference PROPERTIES ENVIRONMENT "PILEGRASP_QUALITY_EQUIVALENCE_GRASPS=60")
add_test(NAME test_quality_fast_vs_reference_1000 COMMAND test_quality_fast_vs_reference)
set_tests_properties(test_quality_fast_vs_reference_1000 PROPERTIES TIMEOUT 3600 LABELS long)
pilegrasp_add_test(test_quality_ranking SOURCES test_ranking.cpp LIBS pilegrasp_quality TIMEOUT 120)
