// Frame readers (PNG, .npy, PCD, camera file) and segmentation scores on hand-made inputs.
#include <catch2/catch.hpp>

#include "frame_io.hpp"
#include "segmentation_metrics.hpp"

#include <pilegrasp/status.hpp>

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>

using namespace pilegrasp;
using namespace pilegrasp::app;
namespace fs = std::filesystem;

namespace {

fs::path scratch_dir() {
  const fs::path d = fs::path(PILEGRASP_BINARY_DIR) / "test_frame_io_files";
  fs::create_directories(d);
  return d;
}

std::string write_text(const std::string& name, const std::string& text) {
  const fs::path p = scratch_dir() / name;
  std::ofstream(p, std::ios::binary) << text;
  return p.string();
}

/// A .npy file (version 1.0) with the given dtype descriptor, shape text and raw data.
std::string write_npy(const std::string& name, const std::string& descr, const std::string& shape, const void* data,
                      std::size_t bytes) {
  std::string header = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': " + shape + ", }";
  while ((10 + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::string file = "\x93NUMPY";
  file += '\x01';
  file += '\x00';
  file += static_cast<char>(header.size() & 0xff);
  file += static_cast<char>((header.size() >> 8) & 0xff);
  file += header;
  file.append(static_cast<const char*>(data), bytes);
  return write_text(name, file);
}

CameraFile camera(int w, int h) {
  CameraFile c;
  c.intrinsics = {w, h, 500.0, 500.0, (w - 1) / 2.0, (h - 1) / 2.0};
  return c;
}

std::string write_color_png(const std::string& name, int w, int h) {
  cv::Mat bgr(h, w, CV_8UC3, cv::Scalar(10, 20, 30));  // B, G, R
  const fs::path p = scratch_dir() / name;
  REQUIRE(cv::imwrite(p.string(), bgr));
  return p.string();
}

/// An organised 5x4 ascii PCD: points at growing depth seen by a pinhole camera (f = 500,
/// principal point (2, 1.5)), one NaN point (u 1, v 0) and one at z = 0 (u 1, v 1), with labels.
std::string ascii_pcd(const std::string& name, int height = 4) {
  std::ostringstream s;
  s << std::setprecision(9);  // rgb is a float holding packed bytes: print every bit
  s << "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z rgb label\nSIZE 4 4 4 4 4\nTYPE F F F F U\nCOUNT 1 1 1 1 1\n"
    << "WIDTH 5\nHEIGHT " << height << "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << 5 * height << "\nDATA ascii\n";
  const std::uint32_t packed = (200u << 16) | (100u << 8) | 50u;  // r, g, b
  float rgb;
  std::memcpy(&rgb, &packed, 4);
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < 5; ++u) {
      const int i = v * 5 + u;
      const double z = 1.0 + 0.1 * i;
      if (i == 1) s << "nan nan nan " << rgb << " 0\n";
      else if (i == 6) s << "0 0 0 " << rgb << " 0\n";
      else s << (u - 2.0) / 500.0 * z << " " << (v - 1.5) / 500.0 * z << " " << z << " " << rgb << " " << 20 + i << "\n";
    }
  return write_text(name, s.str());
}

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("camera file: required keys, unknown keys and transforms are checked", "[frame_io]") {
  const auto good = write_text("cam.yaml", "width: 4\nheight: 3\nfx: 500\nfy: 501\ncx: 2\ncy: 1.5\ndepth_scale: 0.0001\n"
                                           "camera_to_table: [[1,0,0,0],[0,1,0,0],[0,0,1,-1],[0,0,0,1]]\n");
  const CameraFile c = load_camera_file(good);
  CHECK(c.intrinsics.width == 4);
  CHECK(c.intrinsics.fy == 501);
  CHECK(c.depth_scale == 0.0001);
  REQUIRE(c.camera_to_table);
  CHECK((*c.camera_to_table)(2, 3) == -1);
  CHECK_THAT(error_of([] { load_camera_file(write_text("cam2.yaml", "width: 4\nheight: 3\nfx: 500\nfy: 500\ncx: 2\n")); }),
             Catch::Contains("missing key 'cy'"));
  CHECK_THAT(error_of([] { load_camera_file(write_text("cam3.yaml", "width: 4\nheight: 3\nfx: 5\nfy: 5\ncx: 2\ncy: 1\nfocal: 3\n")); }),
             Catch::Contains("unknown key 'focal'"));
  CHECK_THAT(error_of([] {
               load_camera_file(write_text("cam4.yaml", "width: 4\nheight: 3\nfx: 5\nfy: 5\ncx: 2\ncy: 1\n"
                                                        "camera_to_table: [2,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]\n"));
             }),
             Catch::Contains("not a rigid transform"));
  CHECK_THAT(error_of([] { load_camera_file((scratch_dir() / "none.yaml").string()); }), Catch::Contains("cannot open"));
}

TEST_CASE("16-bit depth PNG: scaled to metres, 0 is no measurement", "[frame_io]") {
  const int w = 4, h = 3;
  cv::Mat d(h, w, CV_16UC1, cv::Scalar(1234));
  d.at<std::uint16_t>(1, 2) = 0;
  const auto depth = (scratch_dir() / "depth.png").string();
  REQUIRE(cv::imwrite(depth, d));
  const auto color = write_color_png("color.png", w, h);
  CameraFile cam = camera(w, h);
  const RgbdFrame f = load_rgbd(color, depth, cam);
  CHECK(f.depth_at(0, 0) == Approx(1.234));
  CHECK(std::isnan(f.depth_at(2, 1)));  // never a point at 0 m
  CHECK(f.color[0] == 30);              // RGB order (the PNG is written as BGR)
  CHECK(f.color[2] == 10);
  cam.depth_scale = 0.0001;  // 0.1 mm units
  CHECK(load_rgbd(color, depth, cam).depth_at(0, 0) == Approx(0.1234));
  CHECK_THAT(error_of([&] { load_rgbd(color, depth, camera(5, 3)); }), Catch::Contains("camera file says 5x3"));
  CHECK_THAT(error_of([&] { load_rgbd(color, color, cam); }), Catch::Contains("16-bit single channel"));
  CHECK_THAT(error_of([&] { load_rgbd((scratch_dir() / "missing.png").string(), depth, cam); }),
             Catch::Contains("cannot read the colour image"));
}

TEST_CASE(".npy depth: (H, W) or (H, W, 1) float metres; NaN and 0 are invalid", "[frame_io]") {
  const int w = 3, h = 2;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float values[6] = {0.5f, nan, 0.0f, 0.7f, -1.0f, 0.9f};
  const auto color = write_color_png("color32.png", w, h);
  for (const std::string shape : {"(2, 3)", "(2, 3, 1)"}) {
    const auto path = write_npy("d.npy", "<f4", shape, values, sizeof values);
    const RgbdFrame f = load_rgbd(color, path, camera(w, h));
    CHECK(f.depth_at(0, 0) == Approx(0.5));
    CHECK(std::isnan(f.depth_at(1, 0)));
    CHECK(std::isnan(f.depth_at(2, 0)));  // 0 m
    CHECK(std::isnan(f.depth_at(1, 1)));  // negative
    CHECK(f.depth_at(2, 1) == Approx(0.9));
  }
  const double doubles[6] = {0.5, 0.6, 0.7, 0.8, 0.9, 1.0};
  std::vector<std::size_t> shape;
  const auto d64 = read_npy(write_npy("d64.npy", "<f8", "(2, 3)", doubles, sizeof doubles), shape);
  CHECK(shape == std::vector<std::size_t>{2, 3});
  CHECK(d64[5] == Approx(1.0));
  CHECK_THAT(error_of([&] { load_rgbd(color, write_npy("d3.npy", "<f4", "(3, 2)", values, sizeof values), camera(w, h)); }),
             Catch::Contains("is not (2, 3)"));
  CHECK_THAT(error_of([&] { read_npy(write_npy("i4.npy", "<i4", "(2, 3)", values, sizeof values), shape); }),
             Catch::Contains("dtype '<i4' is not supported"));
  CHECK_THAT(error_of([&] { read_npy(write_npy("short.npy", "<f4", "(4, 3)", values, sizeof values), shape); }),
             Catch::Contains("shorter than its shape"));
  CHECK_THAT(error_of([&] { read_npy(write_text("bad.npy", "not numpy at all"), shape); }), Catch::Contains("not a .npy file"));
}

TEST_CASE("organised PCD: points, colour, labels and fitted intrinsics", "[frame_io]") {
  const PcdFrame p = load_pcd(ascii_pcd("cloud.pcd"));
  REQUIRE(p.frame.width() == 5);
  REQUIRE(p.frame.height() == 4);
  // Exact pinhole points: the least-squares fit recovers f = 500 and the principal point.
  CHECK(p.frame.intrinsics.fx == Approx(500).epsilon(1e-4));
  CHECK(p.frame.intrinsics.fy == Approx(500).epsilon(1e-4));
  CHECK(p.frame.intrinsics.cx == Approx(2.0).margin(1e-3));
  CHECK(p.frame.intrinsics.cy == Approx(1.5).margin(1e-3));
  CHECK(p.frame.depth_at(0, 0) == Approx(1.0));
  CHECK(std::isnan(p.frame.depth_at(1, 0)));  // NaN point
  CHECK(std::isnan(p.frame.depth_at(1, 1)));  // z = 0: never a point at 0 m
  CHECK(p.frame.color[0] == 200);
  CHECK(p.frame.color[1] == 100);
  CHECK(p.frame.color[2] == 50);
  REQUIRE(p.labels.size() == 20);
  CHECK(p.labels[5] == 25);

  // The same cloud stored as binary records.
  {
    std::ostringstream s;
    s << "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 5\nHEIGHT 4\nPOINTS 20\nDATA binary\n";
    std::string text = s.str();
    for (int i = 0; i < 20; ++i) {
      const float z = 2.0f, xyz[3] = {static_cast<float>((i % 5 - 2.0) / 500.0 * z), static_cast<float>((i / 5 - 1.5) / 500.0 * z), z};
      text.append(reinterpret_cast<const char*>(xyz), sizeof xyz);
    }
    const PcdFrame b = load_pcd(write_text("binary.pcd", text));
    CHECK(b.labels.empty());
    CHECK(b.frame.depth_at(4, 3) == Approx(2.0));
    CHECK(b.frame.intrinsics.fx == Approx(500).epsilon(1e-4));
  }
  CHECK_THAT(error_of([] { load_pcd(ascii_pcd("flat.pcd", 1)); }), Catch::Contains("not organised"));
  CHECK_THAT(error_of([] { load_pcd(write_text("nodata.pcd", "VERSION 0.7\nFIELDS x y z\n")); }), Catch::Contains("no DATA line"));
  CHECK_THAT(error_of([] {
               load_pcd(write_text("noz.pcd", "FIELDS x y\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\nWIDTH 1\nHEIGHT 2\nDATA ascii\n1 1\n1 1\n"));
             }),
             Catch::Contains("needs x, y and z"));
  CHECK_THAT(error_of([] {
               load_pcd(write_text("cut.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 2\nDATA ascii\n0 0 1\n"));
             }),
             Catch::Contains("ascii data ends at point 1"));
  CHECK_THAT(error_of([] { load_pcd((scratch_dir() / "missing.pcd").string()); }), Catch::Contains("cannot open"));
}

TEST_CASE("label PNG round trip", "[frame_io]") {
  std::vector<std::uint16_t> labels = {0, 1, 2, 300, 65535, 7};
  const auto path = (scratch_dir() / "labels.png").string();
  write_label_png(path, labels, 3, 2);
  int w = 0, h = 0;
  CHECK(read_label_png(path, w, h) == labels);
  CHECK(w == 3);
  CHECK(h == 2);
  CHECK_THROWS_AS(write_label_png(path, labels, 4, 2), InputError);
}

// Label images are 1-D here: the metrics do not depend on the layout.
TEST_CASE("segmentation scores: perfect, split, merged, ignored pixels", "[metrics]") {
  const std::vector<std::uint32_t> truth = {0, 2, 2, 2, 2, 3, 3, 3, 3, 0};
  SECTION("perfect") {
    const auto s = score_segmentation({0, 5, 5, 5, 5, 9, 9, 9, 9, 0}, truth, {});
    CHECK(s.true_objects == 2);
    CHECK(s.matched == 2);
    CHECK(s.f1 == 1.0);
    CHECK(s.mean_matched_iou == 1.0);
    CHECK(s.over_segmented == 0);
    CHECK(s.under_segmented == 0);
  }
  SECTION("object 2 split 1 + 3 pixels: over-segmented, the larger piece matches") {
    const auto s = score_segmentation({0, 5, 6, 6, 6, 9, 9, 9, 9, 0}, truth, {});
    CHECK(s.predicted_objects == 3);
    CHECK(s.matched == 2);
    CHECK(s.precision == Approx(2.0 / 3));
    CHECK(s.recall == Approx(1.0));
    CHECK(s.f1 == Approx(0.8));
    CHECK(s.over_segmented == 1);
    CHECK(s.under_segmented == 0);
  }
  SECTION("two halves at exactly the threshold IoU: the matching stays one-to-one") {
    const auto s = score_segmentation({0, 5, 5, 6, 6, 9, 9, 9, 9, 0}, truth, {});
    CHECK(s.matched == 2);  // one half and object 3, never both halves
    CHECK(s.precision == Approx(2.0 / 3));
    CHECK(s.over_segmented == 1);
  }
  SECTION("both objects in one prediction: under-segmented, no match") {
    const auto s = score_segmentation({0, 1, 1, 1, 1, 1, 1, 1, 1, 1}, truth, {});
    CHECK(s.matched == 0);
    CHECK(s.f1 == 0.0);
    CHECK(s.under_segmented == 1);
    CHECK(s.over_segmented == 0);
  }
  SECTION("a prediction spilling over ignored pixels still matches exactly") {
    const std::vector<std::uint8_t> ignore = {1, 0, 0, 0, 0, 0, 0, 0, 0, 1};
    const auto s = score_segmentation({5, 5, 5, 5, 5, 9, 9, 9, 9, 9}, truth, ignore);
    CHECK(s.matched == 2);
    CHECK(s.mean_matched_iou == 1.0);
  }
  SECTION("IoU just below the threshold is no match") {
    // Prediction 5 covers 2 of object 2's 4 pixels plus nothing else: IoU 0.5 matches, 1 of 4 does not.
    CHECK(score_segmentation({0, 5, 5, 0, 0, 0, 0, 0, 0, 0}, truth, {}).matched == 1);
    CHECK(score_segmentation({0, 5, 0, 0, 0, 0, 0, 0, 0, 0}, truth, {}).matched == 0);
  }
  CHECK_THROWS(score_segmentation({1, 2}, truth, {}));
}

TEST_CASE("OSD labels: 0 ignored, 1-9 table, 10 k + j parts of object k", "[metrics]") {
  std::vector<std::uint32_t> objects;
  std::vector<std::uint8_t> ignore;
  osd_truth({0, 1, 9, 20, 21, 35, 10}, objects, ignore);
  CHECK(objects == std::vector<std::uint32_t>{0, 0, 0, 2, 2, 3, 0});
  CHECK(ignore == std::vector<std::uint8_t>{1, 0, 0, 0, 0, 0, 0});
  CHECK(foreground_iou({0, 1, 2, 0}, {0, 5, 0, 5}) == Approx(1.0 / 3));
  CHECK(foreground_iou({0, 0}, {0, 0}) == 1.0);
}
