// Parameter declarations (type, default, unit, range, doc) and their validated values.
#pragma once

#include <charconv>
#include <cmath>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "granpipe/error.hpp"

namespace granpipe {

/// A parameter value. Integers and floats are distinct: an int parameter given 2.5 is an error.
using ParamValue = std::variant<bool, std::int64_t, double, std::string>;

enum class ParamType : int { kBool = 0, kInt = 1, kFloat = 2, kString = 3 };

inline const char* param_type_name(ParamType t) {
  switch (t) {
    case ParamType::kBool:
      return "bool";
    case ParamType::kInt:
      return "int";
    case ParamType::kFloat:
      return "float";
    case ParamType::kString:
      return "string";
  }
  return "?";
}

/// One declared parameter. min/max bound int and float values (inclusive); choices restrict
/// strings. The declaration drives validation, `granpipe describe` and the docs.
struct ParamSpec {
  std::string name;
  ParamType type = ParamType::kFloat;
  ParamValue default_value = 0.0;
  std::string unit;
  std::optional<double> min, max;
  std::vector<std::string> choices;
  std::string doc;
};

inline std::string param_value_text(const ParamValue& v) {
  struct V {
    std::string operator()(bool b) const { return b ? "true" : "false"; }
    std::string operator()(std::int64_t i) const { return std::to_string(i); }
    std::string operator()(double d) const {
      // The shortest text that reads back as the same double ("0.49", not 0.48999...).
      char buf[64];
      const auto r = std::to_chars(buf, buf + sizeof buf, d);
      return std::string(buf, r.ptr);
    }
    std::string operator()(const std::string& s) const { return s; }
  };
  return std::visit(V{}, v);
}

/// Validated parameter values of one node: every declared parameter is present (defaults
/// filled in), and each has its declared type.
class ParamValues {
 public:
  template <class>
  friend struct AbiLayout;  // abi_layout.hpp reads the member offsets
  void set(const std::string& name, ParamValue v) { values_[name] = std::move(v); }
  bool has(const std::string& name) const { return values_.count(name) != 0; }
  const std::map<std::string, ParamValue>& all() const { return values_; }

  double get_float(const std::string& name) const { return get<double>(name); }
  std::int64_t get_int(const std::string& name) const { return get<std::int64_t>(name); }
  bool get_bool(const std::string& name) const { return get<bool>(name); }
  const std::string& get_string(const std::string& name) const { return get<std::string>(name); }

 private:
  template <class T>
  const T& get(const std::string& name) const {
    auto it = values_.find(name);
    if (it == values_.end()) throw InternalError("params: no parameter '" + name + "'");
    if (auto* p = std::get_if<T>(&it->second)) return *p;
    throw InternalError("params: parameter '" + name + "' has another type");
  }
  std::map<std::string, ParamValue> values_;
};

/// Checks one value against its declaration; returns an empty string when valid, else the
/// reason ("must be >= 1 (got 0)").
inline std::string check_param(const ParamSpec& spec, const ParamValue& v) {
  auto num = [&](double x) -> std::string {
    if (!std::isfinite(x)) return "must be finite (got " + param_value_text(v) + ")";
    if (spec.min && x < *spec.min)
      return "must be >= " + param_value_text(*spec.min) + " (got " + param_value_text(v) + ")";
    if (spec.max && x > *spec.max)
      return "must be <= " + param_value_text(*spec.max) + " (got " + param_value_text(v) + ")";
    return "";
  };
  switch (spec.type) {
    case ParamType::kBool:
      return std::holds_alternative<bool>(v) ? ""
                                             : "must be a bool (got " + param_value_text(v) + ")";
    case ParamType::kInt:
      if (auto* i = std::get_if<std::int64_t>(&v)) return num(static_cast<double>(*i));
      return "must be an integer (got " + param_value_text(v) + ")";
    case ParamType::kFloat:
      if (auto* d = std::get_if<double>(&v)) return num(*d);
      if (auto* i = std::get_if<std::int64_t>(&v)) return num(static_cast<double>(*i));
      return "must be a number (got " + param_value_text(v) + ")";
    case ParamType::kString:
      if (auto* s = std::get_if<std::string>(&v)) {
        if (spec.choices.empty()) return "";
        for (const auto& c : spec.choices)
          if (c == *s) return "";
        std::string list;
        for (const auto& c : spec.choices) list += (list.empty() ? "" : ", ") + c;
        return "must be one of " + list + " (got " + *s + ")";
      }
      return "must be a string (got " + param_value_text(v) + ")";
  }
  return "has an unknown type";
}

}  // namespace granpipe
