#pragma once
// Output shared by `run` and `bench`: attempt records as JSON, atomic file writes, overlays.
#include <pilegrasp/pick_loop.hpp>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>

namespace pilegrasp::app {

nlohmann::json number_or_null(double v);
/// Image position of a table-frame point, or NaN when it is behind the camera.
Eigen::Vector2d project(const RgbdFrame& f, const Eigen::Vector3d& p_table);
nlohmann::json attempt_json(const AttemptRecord& a, const RgbdFrame* frame);
/// Writes to PATH.tmp and renames, so readers never see a partial file.
void write_atomically(const std::filesystem::path& path, const std::string& text);
/// Colour image with object contours and the chosen grasp.
void write_overlay(const std::filesystem::path& path, const PlanResult& plan, const RgbdFrame& frame, const AttemptRecord* attempt);

}  // namespace pilegrasp::app
