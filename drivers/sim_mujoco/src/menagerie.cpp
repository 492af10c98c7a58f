#include "menagerie.hpp"

#include <pilegrasp/status.hpp>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

namespace pilegrasp::sim {
namespace {

std::string strip_comments(std::string s) {
  for (std::size_t a = s.find("<!--"); a != std::string::npos; a = s.find("<!--", a)) {
    const std::size_t b = s.find("-->", a);
    if (b == std::string::npos) throw InputError("unterminated comment");
    s.erase(a, b + 3 - a);
  }
  return s;
}

/// Position of the next `<tag` that is a whole tag name (followed by space, '>' or '/').
std::size_t find_open(const std::string& s, const std::string& tag, std::size_t from) {
  const std::string open = "<" + tag;
  for (std::size_t p = s.find(open, from); p != std::string::npos; p = s.find(open, p + 1)) {
    const char next = p + open.size() < s.size() ? s[p + open.size()] : '\0';
    if (next == ' ' || next == '>' || next == '/' || next == '\n' || next == '\t' || next == '\r') return p;
  }
  return std::string::npos;
}

/// Inner XML of the first top-most <tag> element (nesting of the same tag counted), or nullopt
/// semantics via `found`.
std::string inner(const std::string& s, const std::string& tag, bool& found) {
  found = false;
  const std::size_t open = find_open(s, tag, 0);
  if (open == std::string::npos) return "";
  const std::size_t open_end = s.find('>', open);
  if (open_end == std::string::npos) return "";
  if (s[open_end - 1] == '/') {  // <tag .../>: present but empty
    found = true;
    return "";
  }
  const std::string close = "</" + tag + ">";
  int depth = 1;
  std::size_t cursor = open_end + 1;
  while (depth > 0) {
    const std::size_t next_open = find_open(s, tag, cursor);
    const std::size_t next_close = s.find(close, cursor);
    if (next_close == std::string::npos) return "";
    if (next_open != std::string::npos && next_open < next_close) {
      const std::size_t e = s.find('>', next_open);
      if (e == std::string::npos) return "";
      if (s[e - 1] != '/') ++depth;
      cursor = e + 1;
    } else {
      if (--depth == 0) {
        found = true;
        return s.substr(open_end + 1, next_close - open_end - 1);
      }
      cursor = next_close + close.size();
    }
  }
  return "";
}

}  // namespace

MenagerieSections read_menagerie_2f85(const std::string& xml_path) {
  namespace fs = std::filesystem;
  std::ifstream in(xml_path);
  if (!in) throw InputError("sim_2f85: cannot read the menagerie 2F-85 model '" + xml_path + "'");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  std::string xml;
  try {
    xml = strip_comments(buffer.str());
  } catch (const InputError& e) {
    throw InputError("sim_2f85: " + xml_path + ": " + e.what());
  }
  MenagerieSections out;
  out.file = xml_path;
  const fs::path dir = fs::absolute(fs::path(xml_path)).parent_path();
  std::smatch match;
  static const std::regex meshdir(R"re(<compiler[^>]*\smeshdir\s*=\s*"([^"]*)")re");
  const fs::path mesh_dir = std::regex_search(xml, match, meshdir) ? fs::path(match[1].str()) : fs::path();
  out.mesh_dir = (mesh_dir.is_absolute() ? mesh_dir : dir / mesh_dir).lexically_normal().string();
  struct Wanted {
    const char* tag;
    std::string* into;
    bool required;
  };
  const Wanted wanted[] = {{"asset", &out.assets, true},       {"default", &out.defaults, true},
                           {"worldbody", &out.worldbody, true}, {"contact", &out.contact, false},
                           {"tendon", &out.tendon, false},      {"equality", &out.equality, false},
                           {"actuator", &out.actuator, true}};
  for (const auto& w : wanted) {
    bool found = false;
    *w.into = inner(xml, w.tag, found);
    if (!found && w.required)
      throw InputError("sim_2f85: the menagerie 2F-85 model '" + xml_path + "' has no <" + w.tag + "> section");
  }
  // Top-level only: the 2F-85 file has one top <default> holding class "2f85".
  if (out.worldbody.find("<body") == std::string::npos)
    throw InputError("sim_2f85: the menagerie 2F-85 model '" + xml_path + "' has no body in <worldbody>");
  return out;
}

}  // namespace pilegrasp::sim
