#pragma once
// A Camera that replays recorded frames from a folder, for `run --dry-run --frames DIR`.
// Host-side (not a plugin): it reuses the host's frame readers (frame_io).
#include "frame_io.hpp"

#include <pilegrasp/devices.hpp>

#include <optional>
#include <string>
#include <vector>

namespace pilegrasp::app {

/// One recorded frame: a colour + depth pair (with the camera file) or an organised PCD.
struct RecordedFrameFiles {
  std::string color, depth, pcd;
};

/// The frames of `dir` in natural order (color_2 before color_10): every `*.pcd`, and every
/// image whose name contains `color` with its partner named with `depth` instead (.png or .npy).
/// Throws InputError naming the folder or the file without a partner.
std::vector<RecordedFrameFiles> list_recorded_frames(const std::string& dir);

class RecordedFramesCamera final : public Camera {
 public:
  /// `camera` is needed for colour + depth pairs (the intrinsics); a PCD carries its own.
  RecordedFramesCamera(std::vector<RecordedFrameFiles> frames, std::optional<CameraFile> camera);
  [[nodiscard]] std::size_t frames_left() const { return frames_.size() - next_; }

 protected:
  void do_configure(const Parameters&) override {}
  /// The next frame, or EndOfStream after the last one; a file that cannot be read is an
  /// InvalidInput error naming it.
  Result<RgbdFrame> do_grab(std::chrono::milliseconds deadline) override;

 private:
  std::vector<RecordedFrameFiles> frames_;
  std::optional<CameraFile> camera_;
  std::size_t next_ = 0;
};

}  // namespace pilegrasp::app
