#pragma once
// A scripted work cell for the pick-loop and loader tests (test fixture, not a product plugin).
// Object k sits at table x = 0.1 * (k + 1), y = 0; the camera encodes which objects are
// present in the first pixels of its depth image, and the segmenter decodes them.
#include <pilegrasp/algorithms.hpp>
#include <pilegrasp/devices.hpp>

namespace test_world {

inline constexpr int kFrameWidth = 16;
inline constexpr int kFrameHeight = 4;
inline double object_x(int k) { return 0.1 * (k + 1); }
inline int object_at_x(double x) { return static_cast<int>(std::lround(x / 0.1)) - 1; }

}  // namespace test_world
