#pragma once
// Parameter schemas: every plugin declares its parameters once; the host validates YAML
// against the schema and hands the plugin a typed, complete Parameters set.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace pilegrasp {

enum class ParamType { Bool, Int, Double, String, DoubleList, StringList };
const char* to_string(ParamType t);

using ParamValue = std::variant<bool, std::int64_t, double, std::string, std::vector<double>,
                                std::vector<std::string>>;

struct ParamSpec {
  std::string name;
  std::vector<ParamType> types;     ///< accepted types; more than one = union (e.g. list or word)
  std::optional<ParamValue> default_value;  ///< absent only when required
  std::optional<double> min;        ///< inclusive; applies to numbers and list elements
  std::optional<double> max;        ///< inclusive
  std::vector<std::string> choices; ///< allowed words for String values
  std::optional<std::size_t> list_size;  ///< exact length for lists
  std::string unit;                 ///< "m", "N", "rad", "1", "" for words
  std::string description;
  bool required = false;
};

/// Fluent builder: ParamBuilder("max_grip_force").number(200).range(0, 1e4).unit("N").doc(...)
class ParamBuilder {
 public:
  explicit ParamBuilder(std::string name) { spec_.name = std::move(name); }
  ParamBuilder& number(double def) { return add(ParamType::Double, def); }
  ParamBuilder& integer(std::int64_t def) { return add(ParamType::Int, def); }
  ParamBuilder& boolean(bool def) { return add(ParamType::Bool, def); }
  ParamBuilder& word(std::string def, std::vector<std::string> choices = {}) {
    spec_.choices = std::move(choices);
    return add(ParamType::String, std::move(def));
  }
  ParamBuilder& numbers(std::vector<double> def, std::optional<std::size_t> size = std::nullopt) {
    spec_.list_size = size;
    return add(ParamType::DoubleList, std::move(def));
  }
  ParamBuilder& words(std::vector<std::string> def) { return add(ParamType::StringList, std::move(def)); }
  /// Also accept this type (a union), without changing the default.
  ParamBuilder& or_type(ParamType t) { spec_.types.push_back(t); return *this; }
  ParamBuilder& choices(std::vector<std::string> c) { spec_.choices = std::move(c); return *this; }
  ParamBuilder& range(double lo, double hi) { spec_.min = lo; spec_.max = hi; return *this; }
  ParamBuilder& at_least(double lo) { spec_.min = lo; return *this; }
  ParamBuilder& unit(std::string u) { spec_.unit = std::move(u); return *this; }
  ParamBuilder& doc(std::string d) { spec_.description = std::move(d); return *this; }
  ParamBuilder& required(ParamType t) {
    spec_.types.push_back(t); spec_.required = true; spec_.default_value.reset(); return *this;
  }
  operator ParamSpec() const { return spec_; }  // NOLINT(implicit)
 private:
  ParamBuilder& add(ParamType t, ParamValue v) {
    spec_.types.push_back(t);
    spec_.default_value = std::move(v);
    return *this;
  }
  ParamSpec spec_;
};

using ParamSchema = std::vector<ParamSpec>;

/// Validated parameter values: every declared name is present (defaults filled in).
class Parameters {
 public:
  Parameters() = default;
  /// Defaults of a schema (throws ConfigError if a required parameter has no value).
  static Parameters defaults(const ParamSchema& schema);
  void set(const std::string& name, ParamValue v) { values_[name] = std::move(v); }
  [[nodiscard]] bool has(const std::string& name) const { return values_.count(name) != 0; }
  [[nodiscard]] const ParamValue& raw(const std::string& name) const;

  [[nodiscard]] double get_double(const std::string& name) const;  ///< Int converts
  [[nodiscard]] std::int64_t get_int(const std::string& name) const;
  [[nodiscard]] bool get_bool(const std::string& name) const;
  [[nodiscard]] const std::string& get_string(const std::string& name) const;
  [[nodiscard]] const std::vector<double>& get_doubles(const std::string& name) const;
  [[nodiscard]] const std::vector<std::string>& get_strings(const std::string& name) const;
  [[nodiscard]] bool is_string(const std::string& name) const;
  [[nodiscard]] const std::map<std::string, ParamValue>& values() const { return values_; }

 private:
  std::map<std::string, ParamValue> values_;
};

/// Checks one value against a spec; returns an empty string if fine, else the reason.
std::string check_param_value(const ParamSpec& spec, const ParamValue& v);
std::string describe_types(const std::vector<ParamType>& types);

}  // namespace pilegrasp
