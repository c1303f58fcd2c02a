// validate_config: a typed configuration checked by the rules of a case file. See config_io.hpp.
#include "io/config_internal.hpp"
#include "solver/diagnostics/stability.hpp"

#include <algorithm>

namespace kelvin {
namespace config_internal {
// ----------------------------------------------------------------------------------------
// Validating a typed configuration (one built in code): every key's value as the key table's
// accessor returns it, checked by the rules Reader::read applies to a TOML node, then the
// cross-field rules of resolve() on a Walk that marks every key of the configuration as given.

std::string value_text(const nlohmann::json& v) {
  if (v.is_number_float()) return fmt_num(v.get<double>());
  if (v.is_string()) return quote_str(v.get<std::string>());
  if (v.is_array()) {
    std::string out = "[";
    for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + value_text(v[i]);
    return out + "]";
  }
  return v.dump();
}

class TypedChecker {
 public:
  explicit TypedChecker(std::string source) : source_(std::move(source)) {}

  void check(const Key& key, const std::string& name, const nlohmann::json& v) const {
    switch (key.type) {
      case Type::real: real(key, name, v); break;
      case Type::integer: integer(key, name, v); break;
      case Type::boolean: break;
      case Type::string: {
        const std::string& str = v.get_ref<const std::string&>();
        if (const std::string p = string_value_problem(str); !p.empty())
          fail(name + (valid_utf8(str) ? " = " + value_text(v) : std::string()) + p);
        break;
      }
      case Type::choice: {
        const std::string& str = v.get_ref<const std::string&>();
        if (std::find(key.choices.begin(), key.choices.end(), str) == key.choices.end())
          fail(name + " = " + value_text(v) + " is not one of " + key.choices_text());
        break;
      }
      case Type::real_pair:
      case Type::int_pair:
        if (v.size() != 2)
          fail(name + " = " + value_text(v) + " has " + std::to_string(v.size()) + " elements: expected a pair");
        [[fallthrough]];
      case Type::real_list:
      case Type::int_list:
        if (v.size() > 100000) fail(name + " has " + std::to_string(v.size()) + " elements: at most 100000 allowed");
        for (std::size_t i = 0; i < v.size(); ++i) {
          const std::string ni = name + "[" + std::to_string(i) + "]";
          if (key.type == Type::real_pair || key.type == Type::real_list)
            real(key, ni, v[i]);
          else
            integer(key, ni, v[i]);
        }
        break;
      case Type::pair_list:
        if (v.size() > 100000) fail(name + " has " + std::to_string(v.size()) + " elements: at most 100000 allowed");
        for (std::size_t i = 0; i < v.size(); ++i) {
          const std::string ni = name + "[" + std::to_string(i) + "]";
          if (v[i].size() != 2) fail(ni + " = " + value_text(v[i]) + " is not a pair [x, y]");
          real(key, ni + "[0]", v[i][0]);
          real(key, ni + "[1]", v[i][1]);
        }
        break;
    }
  }

 private:
  std::string source_;

  [[noreturn]] void fail(const std::string& what) const { throw ConfigError(source_ + ": " + what); }
  static std::string unit_suffix(const Key& key) {
    return key.unit == "-" ? std::string() : " [" + std::string(key.unit) + "]";
  }
  void real(const Key& key, const std::string& name, const nlohmann::json& v) const {
    const double x = v.is_number() ? v.get<double>() : std::nan("");
    if (!std::isfinite(x)) fail(name + " is not finite: must be " + key.range.phrase() + unit_suffix(key));
    if (!key.range.contains(x))
      fail(name + " = " + fmt_num(x) + " is out of range: must be " + key.range.phrase() + unit_suffix(key));
  }
  void integer(const Key& key, const std::string& name, const nlohmann::json& v) const {
    const double x = v.get<double>();
    if (!key.range.contains(x))
      fail(name + " = " + v.dump() + " is out of range: must be an integer " + key.range.phrase() + unit_suffix(key));
  }
};

// A value the accessor returns that stands for "the key's default, none given": null, or an
// empty list (a case file cannot write an empty list for these keys).
bool absent(const nlohmann::json& v) { return v.is_null() || (v.is_array() && v.empty()); }
}  // namespace config_internal

using namespace config_internal;


void validate_config(const RunConfig& cfg) {
  // The same rules as for a case file, on the typed values (no document is written or parsed).
  const std::string src = "configuration";
  const TypedChecker checker(src);
  Walk w;
  w.cfg = cfg;
  for (const Key& k : schema()) {
    if (k.section == "rings" || !k.get) continue;
    const std::string dotted = k.dotted();
    const nlohmann::json v = k.get(cfg);  // a NaN or infinite field stays a (non-finite) number here
    if (absent(v)) continue;
    checker.check(k, dotted, v);
    if (dotted == "output.times")
      w.times = v.get<std::vector<double>>();
    else
      w.seen[dotted] = nullptr;
  }
  for (std::size_t i = 0; i < cfg.rings.size(); ++i) {
    RingSeen rs;
    for (const Key& k : schema()) {
      if (k.section != "rings") continue;
      const nlohmann::json v = k.get_ring(cfg.rings[i]);
      if (absent(v)) continue;
      checker.check(k, "rings[" + std::to_string(i) + "]." + std::string(k.name), v);
      rs.keys.insert(std::string(k.name));
    }
    w.rings.push_back(std::move(rs));
  }
  const Reader rd(src, "");
  resolve(w, rd);
  try {
    check_time_step(cfg);
  } catch (const std::invalid_argument& e) { throw ConfigError(src + ": " + e.what()); }
}

}  // namespace kelvin
