#pragma once
#include <filesystem>
#include <string>
#include <vector>

namespace test_util {

struct CliResult {
  int code = -1;
  std::string out;
  std::string err;
};

/// Runs the pilegrasp executable with `args` (shell-quoted by the caller) and captures output.
CliResult run_cli(const std::string& args, const std::string& env = "");

/// A fresh temporary folder, removed when the object dies.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  /// Writes `text` to `name` inside the folder and returns its full path.
  std::string write(const std::string& name, const std::string& text) const;
 private:
  std::filesystem::path path_;
};

}  // namespace test_util
