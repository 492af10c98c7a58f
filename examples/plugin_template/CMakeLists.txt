# A pilegrasp plugin built outside the pilegrasp tree, against the installed package:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<pilegrasp install prefix> && cmake --build build
#   pilegrasp --plugin-path build plugins
cmake_minimum_required(VERSION 3.25)
project(pilegrasp_plugin_template LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_VISIBILITY_PRESET hidden)

find_package(pilegrasp 0.2 REQUIRED)

# pilegrasp_add_plugin comes with the package: a MODULE library, no "lib" prefix, the
# project's one set of compile flags. Output goes to this build folder.
set(PILEGRASP_PLUGIN_BUILD_DIR ${CMAKE_BINARY_DIR})
pilegrasp_add_plugin(template_index SOURCES centroid_distance_index.cpp)
