#include <pilegrasp/parameters.hpp>
#include <pilegrasp/status.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace pilegrasp {

const char* to_string(ParamType t) {
  switch (t) {
    case ParamType::Bool: return "bool";
    case ParamType::Int: return "int";
    case ParamType::Double: return "number";
    case ParamType::String: return "string";
    case ParamType::DoubleList: return "list of numbers";
    case ParamType::StringList: return "list of strings";
  }
  return "?";
}

std::string describe_types(const std::vector<ParamType>& types) {
  std::string out;
  for (std::size_t i = 0; i < types.size(); ++i) {
    if (i) out += " or ";
    out += to_string(types[i]);
  }
  return out;
}

Parameters Parameters::defaults(const ParamSchema& schema) {
  Parameters p;
  for (const auto& s : schema) {
    if (s.default_value) p.set(s.name, *s.default_value);
    else if (s.required) throw ConfigError("", "required parameter '" + s.name + "' has no value");
  }
  return p;
}

const ParamValue& Parameters::raw(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end()) throw std::out_of_range("parameter '" + name + "' is not declared");
  return it->second;
}

double Parameters::get_double(const std::string& name) const {
  const auto& v = raw(name);
  if (auto d = std::get_if<double>(&v)) return *d;
  if (auto i = std::get_if<std::int64_t>(&v)) return static_cast<double>(*i);
  throw std::invalid_argument("parameter '" + name + "' is not a number");
}
std::int64_t Parameters::get_int(const std::string& name) const {
  const auto& v = raw(name);
  if (auto i = std::get_if<std::int64_t>(&v)) return *i;
  throw std::invalid_argument("parameter '" + name + "' is not an integer");
}
bool Parameters::get_bool(const std::string& name) const {
  const auto& v = raw(name);
  if (auto b = std::get_if<bool>(&v)) return *b;
  throw std::invalid_argument("parameter '" + name + "' is not a bool");
}
const std::string& Parameters::get_string(const std::string& name) const {
  const auto& v = raw(name);
  if (auto s = std::get_if<std::string>(&v)) return *s;
  throw std::invalid_argument("parameter '" + name + "' is not a string");
}
const std::vector<double>& Parameters::get_doubles(const std::string& name) const {
  const auto& v = raw(name);
  if (auto s = std::get_if<std::vector<double>>(&v)) return *s;
  throw std::invalid_argument("parameter '" + name + "' is not a list of numbers");
}
const std::vector<std::string>& Parameters::get_strings(const std::string& name) const {
  const auto& v = raw(name);
  if (auto s = std::get_if<std::vector<std::string>>(&v)) return *s;
  throw std::invalid_argument("parameter '" + name + "' is not a list of strings");
}
bool Parameters::is_string(const std::string& name) const {
  return std::holds_alternative<std::string>(raw(name));
}

namespace {
std::string fmt(double x) {
  std::ostringstream o;
  o << x;
  return o.str();
}
std::string check_number(const ParamSpec& spec, double x, const std::string& what) {
  if (!std::isfinite(x)) return what + " must be a finite number";
  if (spec.min && x < *spec.min) return what + " " + fmt(x) + " is below the minimum " + fmt(*spec.min);
  if (spec.max && x > *spec.max) return what + " " + fmt(x) + " is above the maximum " + fmt(*spec.max);
  return {};
}
}  // namespace

std::string check_param_value(const ParamSpec& spec, const ParamValue& v) {
  const std::string what = "value of '" + spec.name + "'";
  if (auto d = std::get_if<double>(&v)) return check_number(spec, *d, what);
  if (auto i = std::get_if<std::int64_t>(&v)) return check_number(spec, static_cast<double>(*i), what);
  if (auto s = std::get_if<std::string>(&v)) {
    if (!spec.choices.empty() && std::find(spec.choices.begin(), spec.choices.end(), *s) == spec.choices.end()) {
      std::string list;
      for (const auto& c : spec.choices) list += (list.empty() ? "" : ", ") + c;
      return what + " '" + *s + "' is not one of: " + list;
    }
    return {};
  }
  if (auto l = std::get_if<std::vector<double>>(&v)) {
    if (spec.list_size && l->size() != *spec.list_size)
      return what + " must have " + std::to_string(*spec.list_size) + " numbers, got " + std::to_string(l->size());
    for (std::size_t k = 0; k < l->size(); ++k) {
      auto e = check_number(spec, (*l)[k], what + " element " + std::to_string(k + 1));
      if (!e.empty()) return e;
    }
    return {};
  }
  if (auto l = std::get_if<std::vector<std::string>>(&v)) {
    if (spec.list_size && l->size() != *spec.list_size)
      return what + " must have " + std::to_string(*spec.list_size) + " entries";
    return {};
  }
  return {};
}

}  // namespace pilegrasp
