find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
pilegrasp_add_test(test_perception
  SOURCES test_segmentation.cpp test_change_detection.cpp synthetic_scene.cpp
  LIBS pilegrasp_perception opencv_core opencv_imgproc
  TIMEOUT 120 LABELS perception)
