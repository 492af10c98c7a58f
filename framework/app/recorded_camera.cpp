#include "recorded_camera.hpp"

#include <pilegrasp/status.hpp>

#include <algorithm>
#include <cctype>
#include <filesystem>

namespace pilegrasp::app {

namespace fs = std::filesystem;

namespace {

/// Natural order: runs of digits compare as numbers.
bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      std::size_t ie = i, je = j;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
      const std::string na = a.substr(i, ie - i), nb = b.substr(j, je - j);
      const std::string ta = na.substr(std::min(na.find_first_not_of('0'), na.size()));
      const std::string tb = nb.substr(std::min(nb.find_first_not_of('0'), nb.size()));
      if (ta.size() != tb.size()) return ta.size() < tb.size();
      if (ta != tb) return ta < tb;
      i = ie;
      j = je;
      continue;
    }
    if (a[i] != b[j]) return a[i] < b[j];
    ++i;
    ++j;
  }
  return a.size() - i < b.size() - j;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

}  // namespace

std::vector<RecordedFrameFiles> list_recorded_frames(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError("--frames " + dir + ": not a folder");
  std::vector<std::pair<std::string, RecordedFrameFiles>> found;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    const std::string name = entry.path().filename().string();
    const std::string ext = lower(entry.path().extension().string());
    if (ext == ".pcd") {
      found.push_back({name, RecordedFrameFiles{"", "", entry.path().string()}});
      continue;
    }
    const auto at = name.find("color");
    if (at == std::string::npos || (ext != ".png" && ext != ".jpg" && ext != ".jpeg")) continue;
    const std::string stem = entry.path().stem().string();
    const std::string depth_stem = stem.substr(0, at) + "depth" + stem.substr(at + 5);
    std::string depth;
    for (const char* e : {".png", ".npy"}) {
      const fs::path candidate = entry.path().parent_path() / (depth_stem + e);
      if (fs::is_regular_file(candidate, ec)) {
        depth = candidate.string();
        break;
      }
    }
    if (depth.empty()) throw InputError(entry.path().string() + ": no depth partner " + depth_stem + ".png or " + depth_stem + ".npy");
    found.push_back({name, RecordedFrameFiles{entry.path().string(), depth, ""}});
  }
  if (found.empty())
    throw InputError("--frames " + dir + ": no frames (expected *color*.png with *depth*.png|.npy partners, or .pcd files)");
  std::sort(found.begin(), found.end(), [](const auto& x, const auto& y) { return natural_less(x.first, y.first); });
  std::vector<RecordedFrameFiles> out;
  for (auto& f : found) out.push_back(std::move(f.second));
  return out;
}

RecordedFramesCamera::RecordedFramesCamera(std::vector<RecordedFrameFiles> frames, std::optional<CameraFile> camera)
    : frames_(std::move(frames)), camera_(std::move(camera)) {
  for (const auto& f : frames_)
    if (f.pcd.empty() && !camera_)
      throw InputError(f.color + ": a colour + depth frame needs a camera file (--camera K.yaml or camera.yaml in the frames folder)");
}

Result<RgbdFrame> RecordedFramesCamera::do_grab(std::chrono::milliseconds) {
  if (next_ >= frames_.size())
    return Status::error(ErrorCode::EndOfStream, "all " + std::to_string(frames_.size()) + " recorded frames used");
  const RecordedFrameFiles& f = frames_[next_];
  const std::uint64_t sequence = next_++;
  try {
    RgbdFrame frame = f.pcd.empty() ? load_rgbd(f.color, f.depth, *camera_) : load_pcd(f.pcd).frame;
    if (!f.pcd.empty() && camera_ && camera_->camera_to_table) {
      frame.camera_to_table = *camera_->camera_to_table;
      frame.has_camera_to_table = true;
    }
    frame.sequence = sequence;
    return frame;
  } catch (const std::exception& e) {
    return Status::error(ErrorCode::InvalidInput, e.what());
  }
}

}  // namespace pilegrasp::app
