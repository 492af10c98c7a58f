// Frame readers (PNG, .npy, PCD) and the camera file. The PCD reader follows the format
// description in PCL's documentation (header, then ascii / binary / LZF binary_compressed data);
// it is written here so that the host does not load PCL and VTK for one file format.
#include "frame_io.hpp"

#include <pilegrasp/status.hpp>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

namespace pilegrasp::app {

namespace {

constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();

std::string where(const std::string& file, const YAML::Node& n) {
  const auto m = n.Mark();
  return file + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1);
}

double number(const std::string& file, const YAML::Node& n, const std::string& key) {
  try {
    return n.as<double>();
  } catch (const YAML::Exception&) {
    throw ConfigError(where(file, n), key + ": expected a number");
  }
}

}  // namespace

CameraFile load_camera_file(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw ConfigError(path, "cannot open camera file");
  } catch (const YAML::ParserException& e) {
    throw ConfigError(path + ":" + std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1), e.msg);
  }
  if (!root.IsMap()) throw ConfigError(where(path, root), "camera file must be a map of width, height, fx, fy, cx, cy, ...");
  static const std::set<std::string> known{"width", "height", "fx", "fy", "cx", "cy", "depth_scale", "camera_to_table"};
  for (const auto& kv : root) {
    const auto key = kv.first.as<std::string>();
    if (!known.count(key))
      throw ConfigError(where(path, kv.first), "unknown key '" + key +
                                                   "' (known: width, height, fx, fy, cx, cy, depth_scale, camera_to_table)");
  }
  CameraFile cam;
  auto required = [&](const char* key) {
    const YAML::Node n = root[key];
    if (!n) throw ConfigError(where(path, root), std::string("missing key '") + key + "'");
    return number(path, n, key);
  };
  const double w = required("width"), h = required("height");
  if (w < 1 || h < 1 || w != std::floor(w) || h != std::floor(h))
    throw ConfigError(where(path, root["width"]), "width and height must be positive integers");
  cam.intrinsics.width = static_cast<int>(w);
  cam.intrinsics.height = static_cast<int>(h);
  cam.intrinsics.fx = required("fx");
  cam.intrinsics.fy = required("fy");
  cam.intrinsics.cx = required("cx");
  cam.intrinsics.cy = required("cy");
  if (!(cam.intrinsics.fx > 0) || !(cam.intrinsics.fy > 0))
    throw ConfigError(where(path, root["fx"]), "fx and fy must be positive (pixels)");
  if (const YAML::Node n = root["depth_scale"]) {
    cam.depth_scale = number(path, n, "depth_scale");
    if (!(cam.depth_scale > 0)) throw ConfigError(where(path, n), "depth_scale must be positive (metres per depth unit)");
  }
  if (const YAML::Node n = root["camera_to_table"]) {
    std::vector<double> v;
    if (!n.IsSequence()) throw ConfigError(where(path, n), "camera_to_table: expected 16 numbers or 4 rows of 4");
    for (const auto& e : n) {
      if (e.IsSequence()) {
        if (e.size() != 4) throw ConfigError(where(path, e), "camera_to_table: each row needs 4 numbers");
        for (const auto& x : e) v.push_back(number(path, x, "camera_to_table"));
      } else {
        v.push_back(number(path, e, "camera_to_table"));
      }
    }
    if (v.size() != 16) throw ConfigError(where(path, n), "camera_to_table: expected 16 numbers, got " + std::to_string(v.size()));
    Eigen::Matrix4d t;
    for (int i = 0; i < 16; ++i) t(i / 4, i % 4) = v[static_cast<std::size_t>(i)];
    const Eigen::Matrix3d r = t.topLeftCorner<3, 3>();
    if ((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-3 ||
        (t.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9)
      throw ConfigError(where(path, n), "camera_to_table: not a rigid transform (rotation not orthonormal or last row not 0 0 0 1)");
    cam.camera_to_table = t;
  }
  return cam;
}

std::vector<float> read_npy(const std::string& path, std::vector<std::size_t>& shape) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(path + ": cannot open");
  char magic[6];
  f.read(magic, 6);
  if (!f || std::memcmp(magic, "\x93NUMPY", 6) != 0) throw InputError(path + ": not a .npy file");
  unsigned char version[2];
  f.read(reinterpret_cast<char*>(version), 2);
  std::uint32_t header_len = 0;
  if (version[0] == 1) {
    unsigned char b[2];
    f.read(reinterpret_cast<char*>(b), 2);
    header_len = b[0] | (b[1] << 8);
  } else {
    unsigned char b[4];
    f.read(reinterpret_cast<char*>(b), 4);
    header_len = b[0] | (b[1] << 8) | (b[2] << 16) | (static_cast<std::uint32_t>(b[3]) << 24);
  }
  std::string header(header_len, '\0');
  f.read(header.data(), header_len);
  if (!f) throw InputError(path + ": truncated .npy header");
  auto field = [&](const std::string& key) {
    const auto p = header.find("'" + key + "'");
    if (p == std::string::npos) throw InputError(path + ": .npy header has no '" + key + "'");
    return header.substr(header.find(':', p) + 1);
  };
  std::string descr = field("descr");
  descr = descr.substr(descr.find('\'') + 1);
  descr = descr.substr(0, descr.find('\''));
  if (field("fortran_order").find("True") < field("fortran_order").find(','))
    throw InputError(path + ": Fortran-ordered .npy arrays are not supported");
  std::string shape_text = field("shape");
  shape_text = shape_text.substr(shape_text.find('(') + 1);
  shape_text = shape_text.substr(0, shape_text.find(')'));
  shape.clear();
  std::stringstream ss(shape_text);
  std::string item;
  while (std::getline(ss, item, ','))
    if (item.find_first_of("0123456789") != std::string::npos) shape.push_back(std::stoul(item));
  std::size_t count = 1;
  for (auto s : shape) count *= s;
  std::vector<float> out(count);
  if (descr == "<f4") {
    f.read(reinterpret_cast<char*>(out.data()), static_cast<std::streamsize>(count * 4));
  } else if (descr == "<f8") {
    std::vector<double> d(count);
    f.read(reinterpret_cast<char*>(d.data()), static_cast<std::streamsize>(count * 8));
    for (std::size_t i = 0; i < count; ++i) out[i] = static_cast<float>(d[i]);
  } else {
    throw InputError(path + ": .npy dtype '" + descr + "' is not supported (float32 or float64 metres)");
  }
  if (!f) throw InputError(path + ": .npy data shorter than its shape");
  return out;
}

RgbdFrame load_rgbd(const std::string& color_path, const std::string& depth_path, const CameraFile& camera) {
  RgbdFrame frame;
  frame.intrinsics = camera.intrinsics;
  const int w = camera.intrinsics.width, h = camera.intrinsics.height;
  const cv::Mat bgr = cv::imread(color_path, cv::IMREAD_COLOR);
  if (bgr.empty()) throw InputError(color_path + ": cannot read the colour image");
  if (bgr.cols != w || bgr.rows != h)
    throw InputError(color_path + ": colour image is " + std::to_string(bgr.cols) + "x" + std::to_string(bgr.rows) +
                     " but the camera file says " + std::to_string(w) + "x" + std::to_string(h));
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  frame.color.assign(rgb.data, rgb.data + rgb.total() * 3);
  frame.depth.assign(static_cast<std::size_t>(w) * h, kNaNf);
  const bool npy = depth_path.size() > 4 && depth_path.substr(depth_path.size() - 4) == ".npy";
  if (npy) {
    std::vector<std::size_t> shape;
    auto d = read_npy(depth_path, shape);
    const bool ok = (shape.size() == 2 || (shape.size() == 3 && shape[2] == 1)) && shape[0] == static_cast<std::size_t>(h) &&
                    shape[1] == static_cast<std::size_t>(w);
    if (!ok) {
      std::string s;
      for (auto x : shape) s += (s.empty() ? "" : ", ") + std::to_string(x);
      throw InputError(depth_path + ": depth shape (" + s + ") is not (" + std::to_string(h) + ", " + std::to_string(w) +
                       ") or (" + std::to_string(h) + ", " + std::to_string(w) + ", 1)");
    }
    for (std::size_t i = 0; i < d.size(); ++i) frame.depth[i] = (std::isfinite(d[i]) && d[i] > 0) ? d[i] : kNaNf;
  } else {
    const cv::Mat d = cv::imread(depth_path, cv::IMREAD_ANYDEPTH | cv::IMREAD_GRAYSCALE);
    if (d.empty()) throw InputError(depth_path + ": cannot read the depth image");
    if (d.type() != CV_16UC1) throw InputError(depth_path + ": depth PNG must be 16-bit single channel");
    if (d.cols != w || d.rows != h)
      throw InputError(depth_path + ": depth image is " + std::to_string(d.cols) + "x" + std::to_string(d.rows) +
                       " but the camera file says " + std::to_string(w) + "x" + std::to_string(h));
    for (int v = 0; v < h; ++v) {
      const auto* row = d.ptr<std::uint16_t>(v);
      for (int u = 0; u < w; ++u)
        if (row[u] != 0) frame.depth[static_cast<std::size_t>(v) * w + u] = static_cast<float>(row[u] * camera.depth_scale);
    }
  }
  if (camera.camera_to_table) {
    frame.camera_to_table = *camera.camera_to_table;
    frame.has_camera_to_table = true;
  }
  return frame;
}

namespace {

/// LZF decompression as described by the liblzf format: a control byte < 32 starts a literal
/// run of ctrl + 1 bytes; otherwise a back reference of length (ctrl >> 5) + 2 (7 = extended by
/// the next byte) at distance ((ctrl & 31) << 8) + next byte + 1.
std::vector<std::uint8_t> lzf_decompress(const std::uint8_t* in, std::size_t in_len, std::size_t out_len, const std::string& path) {
  std::vector<std::uint8_t> out(out_len);
  std::size_t ip = 0, op = 0;
  auto fail = [&]() { throw InputError(path + ": corrupt binary_compressed data"); };
  while (ip < in_len) {
    const unsigned ctrl = in[ip++];
    if (ctrl < 32) {
      const std::size_t len = ctrl + 1;
      if (ip + len > in_len || op + len > out_len) fail();
      std::memcpy(&out[op], &in[ip], len);
      ip += len;
      op += len;
    } else {
      std::size_t len = ctrl >> 5;
      if (len == 7) {
        if (ip >= in_len) fail();
        len += in[ip++];
      }
      len += 2;
      if (ip >= in_len) fail();
      const std::size_t back = ((ctrl & 31u) << 8) + in[ip++] + 1;
      if (back > op || op + len > out_len) fail();
      for (std::size_t k = 0; k < len; ++k, ++op) out[op] = out[op - back];  // may overlap
    }
  }
  if (op != out_len) fail();
  return out;
}

struct PcdField {
  std::string name;
  int size = 4;
  char type = 'F';
  int count = 1;
  std::size_t offset = 0;  ///< within a point record
};

double read_value(const std::uint8_t* p, const PcdField& f) {
  switch (f.type) {
    case 'F': {
      if (f.size == 4) { float v; std::memcpy(&v, p, 4); return v; }
      double v; std::memcpy(&v, p, 8); return v;
    }
    case 'U': {
      if (f.size == 1) return *p;
      if (f.size == 2) { std::uint16_t v; std::memcpy(&v, p, 2); return v; }
      std::uint32_t v; std::memcpy(&v, p, 4); return v;
    }
    default: {
      if (f.size == 1) return static_cast<std::int8_t>(*p);
      if (f.size == 2) { std::int16_t v; std::memcpy(&v, p, 2); return v; }
      std::int32_t v; std::memcpy(&v, p, 4); return v;
    }
  }
}

}  // namespace

PcdFrame load_pcd(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(path + ": cannot open");
  std::vector<PcdField> fields;
  int width = 0, height = 0;
  std::size_t points = 0;
  std::string data;
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream ss(line);
    std::string key;
    ss >> key;
    if (key == "FIELDS") {
      std::string n;
      while (ss >> n) fields.push_back({n});
    } else if (key == "SIZE") {
      for (auto& fd : fields) ss >> fd.size;
    } else if (key == "TYPE") {
      for (auto& fd : fields) ss >> fd.type;
    } else if (key == "COUNT") {
      for (auto& fd : fields) ss >> fd.count;
    } else if (key == "WIDTH") {
      ss >> width;
    } else if (key == "HEIGHT") {
      ss >> height;
    } else if (key == "POINTS") {
      ss >> points;
    } else if (key == "DATA") {
      ss >> data;
      break;
    }
  }
  if (data.empty()) throw InputError(path + ": no DATA line (not a PCD file?)");
  if (height <= 1) throw InputError(path + ": the cloud is not organised (HEIGHT " + std::to_string(height) + "); an image-shaped cloud is needed");
  const std::size_t n = static_cast<std::size_t>(width) * height;
  std::size_t record = 0;
  for (auto& fd : fields) {
    fd.offset = record;
    record += static_cast<std::size_t>(fd.size) * fd.count;
  }
  auto find = [&](const std::string& name) -> const PcdField* {
    for (const auto& fd : fields) if (fd.name == name) return &fd;
    return nullptr;
  };
  const PcdField *fx = find("x"), *fy = find("y"), *fz = find("z");
  if (!fx || !fy || !fz) throw InputError(path + ": the cloud needs x, y and z fields");
  const PcdField* frgb = find("rgba") ? find("rgba") : find("rgb");
  const PcdField* flabel = find("label");

  // Every point as one record (array of structures), whatever the storage.
  std::vector<std::uint8_t> records(n * record);
  if (data == "ascii") {
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::getline(f, line)) throw InputError(path + ": ascii data ends at point " + std::to_string(i));
      std::stringstream ss(line);
      for (const auto& fd : fields)
        for (int c = 0; c < fd.count; ++c) {
          std::string tok;
          ss >> tok;
          std::uint8_t* dst = &records[i * record + fd.offset + static_cast<std::size_t>(c) * fd.size];
          if (fd.type == 'F') {
            const double v = (tok == "nan" || tok == "NaN") ? std::numeric_limits<double>::quiet_NaN() : std::stod(tok);
            if (fd.size == 4) { const float x = static_cast<float>(v); std::memcpy(dst, &x, 4); }
            else std::memcpy(dst, &v, 8);
          } else {
            const auto v = static_cast<std::uint64_t>(std::stoull(tok));  // rgb as an unsigned integer
            std::memcpy(dst, &v, static_cast<std::size_t>(fd.size));
          }
        }
    }
  } else if (data == "binary") {
    f.read(reinterpret_cast<char*>(records.data()), static_cast<std::streamsize>(records.size()));
    if (!f) throw InputError(path + ": binary data shorter than WIDTH*HEIGHT points");
  } else if (data == "binary_compressed") {
    std::uint32_t sizes[2];
    f.read(reinterpret_cast<char*>(sizes), 8);
    if (!f || sizes[1] != n * record) throw InputError(path + ": binary_compressed sizes do not match the header");
    std::vector<std::uint8_t> packed(sizes[0]);
    f.read(reinterpret_cast<char*>(packed.data()), sizes[0]);
    if (!f) throw InputError(path + ": binary_compressed data is truncated");
    const auto soa = lzf_decompress(packed.data(), packed.size(), sizes[1], path);
    // Compressed data stores each field for all points in turn (structure of arrays).
    std::size_t base = 0;
    for (const auto& fd : fields) {
      const std::size_t fs = static_cast<std::size_t>(fd.size) * fd.count;
      for (std::size_t i = 0; i < n; ++i) std::memcpy(&records[i * record + fd.offset], &soa[base + i * fs], fs);
      base += n * fs;
    }
  } else {
    throw InputError(path + ": DATA " + data + " is not supported (ascii, binary, binary_compressed)");
  }

  PcdFrame out;
  RgbdFrame& fr = out.frame;
  fr.intrinsics.width = width;
  fr.intrinsics.height = height;
  fr.color.assign(3 * n, 0);
  fr.depth.assign(n, kNaNf);
  if (flabel) out.labels.assign(n, 0);
  // Least squares for u = fx * (x/z) + cx and v = fy * (y/z) + cy over the valid points.
  double su = 0, suu = 0, sa = 0, sau = 0, sv = 0, svv = 0, sb = 0, sbv = 0;
  std::size_t valid = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t* rec = &records[i * record];
    const double x = read_value(rec + fx->offset, *fx), y = read_value(rec + fy->offset, *fy), z = read_value(rec + fz->offset, *fz);
    if (frgb) {
      std::uint32_t packed;
      std::memcpy(&packed, rec + frgb->offset, 4);  // float or uint: the bytes are b, g, r, a
      fr.color[3 * i + 0] = static_cast<std::uint8_t>((packed >> 16) & 0xff);
      fr.color[3 * i + 1] = static_cast<std::uint8_t>((packed >> 8) & 0xff);
      fr.color[3 * i + 2] = static_cast<std::uint8_t>(packed & 0xff);
    }
    if (flabel) out.labels[i] = static_cast<std::uint32_t>(read_value(rec + flabel->offset, *flabel));
    if (!(std::isfinite(x) && std::isfinite(y) && std::isfinite(z) && z > 0)) continue;
    fr.depth[i] = static_cast<float>(z);
    const double u = static_cast<double>(i % width), v = static_cast<double>(i / width);
    const double a = x / z, b = y / z;
    sa += a; su += u; sau += a * u; suu += a * a;
    sb += b; sv += v; sbv += b * v; svv += b * b;
    ++valid;
  }
  if (valid < 10) throw InputError(path + ": fewer than 10 valid points; cannot recover the camera");
  const double m = static_cast<double>(valid);
  const double fxv = (m * sau - sa * su) / (m * suu - sa * sa);
  const double fyv = (m * sbv - sb * sv) / (m * svv - sb * sb);
  if (!(std::isfinite(fxv) && fxv > 0 && std::isfinite(fyv) && fyv > 0))
    throw InputError(path + ": the points are not an organised pinhole image (fitted focal length not positive)");
  fr.intrinsics.fx = fxv;
  fr.intrinsics.fy = fyv;
  fr.intrinsics.cx = (su - fxv * sa) / m;
  fr.intrinsics.cy = (sv - fyv * sb) / m;
  return out;
}

void write_rgbd(const std::string& dir, const std::string& stem, const RgbdFrame& frame, double depth_scale) {
  const int w = frame.width(), h = frame.height();
  if (w <= 0 || h <= 0 || frame.color.size() != static_cast<std::size_t>(w) * h * 3 || frame.depth.size() != static_cast<std::size_t>(w) * h)
    throw InputError("write_rgbd: the frame's colour or depth buffer does not match its " + std::to_string(w) + "x" + std::to_string(h) + " intrinsics");
  if (!(depth_scale > 0)) throw InputError("write_rgbd: depth_scale must be positive");
  std::filesystem::create_directories(dir);
  cv::Mat rgb(h, w, CV_8UC3, const_cast<std::uint8_t*>(frame.color.data())), bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  const std::string color_path = dir + "/" + stem + "_color.png", depth_path = dir + "/" + stem + "_depth.png";
  if (!cv::imwrite(color_path, bgr)) throw std::runtime_error("cannot write " + color_path);
  cv::Mat depth(h, w, CV_16UC1);
  for (int v = 0; v < h; ++v) {
    auto* row = depth.ptr<std::uint16_t>(v);
    for (int u = 0; u < w; ++u) {
      const double units = std::round(frame.depth_at(u, v) / depth_scale);
      row[u] = (std::isfinite(units) && units >= 1 && units <= 65535) ? static_cast<std::uint16_t>(units) : 0;
    }
  }
  if (!cv::imwrite(depth_path, depth)) throw std::runtime_error("cannot write " + depth_path);
  const std::string camera_path = dir + "/camera.yaml";
  if (std::filesystem::exists(camera_path)) return;
  std::ostringstream y;
  y.precision(17);
  const CameraIntrinsics& k = frame.intrinsics;
  y << "width: " << w << "\nheight: " << h << "\nfx: " << k.fx << "\nfy: " << k.fy << "\ncx: " << k.cx << "\ncy: " << k.cy
    << "\ndepth_scale: " << depth_scale << "\n";
  if (frame.has_camera_to_table) {
    y << "camera_to_table:\n";
    for (int r = 0; r < 4; ++r)
      y << "  - [" << frame.camera_to_table(r, 0) << ", " << frame.camera_to_table(r, 1) << ", " << frame.camera_to_table(r, 2) << ", "
        << frame.camera_to_table(r, 3) << "]\n";
  }
  std::ofstream f(camera_path);
  f << y.str();
  if (!f) throw std::runtime_error("cannot write " + camera_path);
}

void write_label_png(const std::string& path, const std::vector<std::uint16_t>& labels, int width, int height) {
  if (labels.size() != static_cast<std::size_t>(width) * height) throw InputError(path + ": label buffer does not match its size");
  const cv::Mat m(height, width, CV_16UC1, const_cast<std::uint16_t*>(labels.data()));
  if (!cv::imwrite(path, m)) throw std::runtime_error("cannot write " + path);
}

std::vector<std::uint16_t> read_label_png(const std::string& path, int& width, int& height) {
  const cv::Mat m = cv::imread(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_GRAYSCALE);
  if (m.empty()) throw InputError(path + ": cannot read the label image");
  cv::Mat m16;
  if (m.type() == CV_16UC1) m16 = m;
  else if (m.type() == CV_8UC1) m.convertTo(m16, CV_16U);
  else throw InputError(path + ": label image must be 8- or 16-bit single channel");
  width = m16.cols;
  height = m16.rows;
  std::vector<std::uint16_t> out(m16.total());
  for (int v = 0; v < height; ++v) std::memcpy(&out[static_cast<std::size_t>(v) * width], m16.ptr<std::uint16_t>(v), width * 2);
  return out;
}

nlohmann::json object_json(const DetectedObject& o) {
  auto pixels = [](const PixelContour& c) {
    nlohmann::json a = nlohmann::json::array();
    for (const auto& p : c) a.push_back({p.x(), p.y()});
    return a;
  };
  auto metres = [](const Polygon2d& c) {
    nlohmann::json a = nlohmann::json::array();
    for (const auto& p : c) a.push_back({p.x(), p.y()});
    return a;
  };
  nlohmann::json holes_px = nlohmann::json::array(), holes_m = nlohmann::json::array();
  for (const auto& h : o.holes_px) holes_px.push_back(pixels(h));
  for (const auto& h : o.holes_m) holes_m.push_back(metres(h));
  return {{"id", o.id},
          {"contour_px", pixels(o.contour_px)},
          {"holes_px", holes_px},
          {"polygon_m", metres(o.polygon_m)},
          {"holes_m", holes_m},
          {"centroid_m", {o.centroid_m.x(), o.centroid_m.y(), o.centroid_m.z()}},
          {"area_m2", o.area_m2},
          {"top_height_m", o.top_height_m},
          {"volume_m3", o.volume_m3},
          {"confidence", o.confidence}};
}

nlohmann::json objects_json(const std::vector<DetectedObject>& objects) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& o : objects) a.push_back(object_json(o));
  return {{"objects", a}};
}

}  // namespace pilegrasp::app
