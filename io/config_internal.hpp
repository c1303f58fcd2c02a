#pragma once
// The parts of the case-file reader that its files share (io/config_*.cpp only; the public
// interface is io/config_io.hpp): the key table's types, the text helpers of its messages,
// the value reader and the walk of a document. See config_io.hpp for the order of work.
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>
#include <toml++/toml.h>

#include "io/config_io.hpp"

namespace kelvin::config_internal {

using Pair = std::array<double, 2>;
constexpr double inf = std::numeric_limits<double>::infinity();
constexpr std::uintmax_t max_file_bytes = 1u << 20;  // a case file is a page of text
constexpr double max_steps = 1e9;                    // guards against runs nobody meant
constexpr double whole_step_tolerance = 1e-9;        // output times: |t - k dt| <= 1e-9 t

// Small text helpers (config_text.cpp).
std::string fmt_num(double x);
std::string quote_str(std::string_view s);
std::string trim(std::string_view s);
std::size_t utf8_length(std::string_view s);
bool valid_utf8(std::string_view s);
std::string utf8_char_at(std::string_view s, std::size_t pos);
std::string string_value_problem(std::string_view s);
std::string lower(std::string_view s);
std::string leaf(std::string_view dotted);
std::string head(std::string_view dotted);
std::string closest(std::string_view given, const std::vector<std::string>& candidates);
std::string render(const toml::node& n);
std::string_view type_name(const toml::node& n);

// ----------------------------------------------------------------------------------------
// The schema.

enum class Type { real, integer, boolean, string, choice, real_pair, int_pair, real_list, int_list, pair_list };

struct Range {
  double lo = -inf, hi = inf;
  bool lo_open = false, hi_open = false;
  bool contains(double x) const {
    if (lo_open ? !(x > lo) : !(x >= lo)) return false;
    if (hi_open ? !(x < hi) : !(x <= hi)) return false;
    return true;
  }
  bool unbounded() const { return lo == -inf && hi == inf; }
  std::string text() const {       // "> 0", ">= 3", "[2, 8192]"
    auto fmt_num = [](double x) {  // bounds such as 10000000 as integers, not 1e+07
      return x == std::floor(x) && std::abs(x) < 1e15 ? std::to_string(static_cast<long long>(x)) : config_internal::fmt_num(x);
    };
    if (lo != -inf && hi != inf)
      return std::string(lo_open ? "(" : "[") + fmt_num(lo) + ", " + fmt_num(hi) + (hi_open ? ")" : "]");
    if (lo != -inf) return std::string(lo_open ? "> " : ">= ") + fmt_num(lo);
    if (hi != inf) return std::string(hi_open ? "< " : "<= ") + fmt_num(hi);
    return "finite";
  }
  // For messages: "must be " + phrase(): "> 0", "in [2, 8192]", "finite".
  std::string phrase() const { return (lo != -inf && hi != inf ? "in " : "") + text(); }
};

struct Value {
  double real = 0;
  long long integer = 0;
  bool boolean = false;
  std::string str;
  std::vector<double> reals;    // real_pair, real_list
  std::vector<long long> ints;  // int_pair, int_list
  std::vector<Pair> pairs;      // pair_list
};

using Apply = void (*)(RunConfig&, const Value&);
using Get = nlohmann::json (*)(const RunConfig&);
using ApplyRing = void (*)(RingSpec&, const Value&);
using GetRing = nlohmann::json (*)(const RingSpec&);

struct Key {
  std::string_view section;  // "rings" for the keys of each [[rings]] table
  std::string_view name;
  Type type;
  std::string_view default_text;
  std::string_view unit;
  Range range;
  std::vector<std::string_view> choices;
  std::string_view doc;
  Apply apply = nullptr;
  Get get = nullptr;
  ApplyRing apply_ring = nullptr;
  GetRing get_ring = nullptr;

  std::string dotted() const { return std::string(section) + (section == "rings" ? "[]." : ".") + std::string(name); }
  std::string choices_text() const {
    std::string out;
    for (std::size_t i = 0; i < choices.size(); ++i) out += (i ? ", " : "") + quote_str(choices[i]);
    return out;
  }
  std::string allowed_text() const {
    if (type == Type::choice) return choices_text();
    if (type == Type::boolean) return "true, false";
    if (type == Type::string) return "non-empty, at most 200 characters";
    std::string r = range.text();
    if (type == Type::integer || type == Type::int_pair || type == Type::int_list)
      return range.unbounded() ? "any integer" : "integer " + r;
    return r;
  }
};

// The key table and its look-ups (config_schema.cpp).
const std::vector<Key>& schema();
const Key* find_key(std::string_view section, std::string_view name);
bool is_section(std::string_view s);
std::vector<std::string> main_candidates();
std::vector<std::string> ring_candidates(std::size_t i);
std::string unknown_key_message(std::string_view given, const std::vector<std::string>& candidates);
bool is_value_text(std::string_view text);

// ----------------------------------------------------------------------------------------
// Reading one value.

class Reader {
 public:
  // no_position: the label for nodes without a source position (copied in by --set).
  explicit Reader(std::string_view source, std::string_view no_position = " (--set)")
      : source_(source), no_position_(no_position) {}

  [[noreturn]] void fail(const toml::node* n, const std::string& what) const {
    throw ConfigError(where(n) + ": " + what);
  }
  std::string where(const toml::node* n) const {
    if (!n) return source_;
    auto line = n->source().begin.line;
    if (line > 0) return source_ + ":" + std::to_string(line);
    return source_ + no_position_;  // nodes copied in from overrides carry no source position
  }
  const std::string& source() const { return source_; }

  Value read(const Key& key, const std::string& name, const toml::node& n) const {
    Value v;
    switch (key.type) {
      case Type::real: v.real = real(key, name, n); break;
      case Type::integer: v.integer = integer(key, name, n); break;
      case Type::boolean:
        if (!n.is_boolean()) wrong_type(key, name, n, "a boolean (true or false)");
        v.boolean = n.as_boolean()->get();
        break;
      case Type::string: {
        if (!n.is_string()) wrong_type(key, name, n, "a string");
        v.str = n.as_string()->get();
        if (const std::string p = string_value_problem(v.str); !p.empty()) fail(&n, name + " = " + render(n) + p);
        break;
      }
      case Type::choice: {
        if (!n.is_string()) wrong_type(key, name, n, "a string, one of " + key.choices_text());
        v.str = n.as_string()->get();
        if (std::find(key.choices.begin(), key.choices.end(), v.str) == key.choices.end()) {
          std::vector<std::string> cands(key.choices.begin(), key.choices.end());
          std::string s = closest(v.str, cands);
          fail(&n, name + " = " + render(n) + " is not one of " + key.choices_text() +
                       (s.empty() ? "" : " (did you mean " + quote_str(s) + "?)"));
        }
        break;
      }
      case Type::real_pair: {
        const auto& a = array(key, name, n, 2, 2);
        for (std::size_t i = 0; i < 2; ++i)
          v.reals.push_back(real(key, name + "[" + std::to_string(i) + "]", *a.get(i)));
        break;
      }
      case Type::int_pair: {
        const auto& a = array(key, name, n, 2, 2);
        for (std::size_t i = 0; i < 2; ++i)
          v.ints.push_back(integer(key, name + "[" + std::to_string(i) + "]", *a.get(i)));
        break;
      }
      case Type::real_list: {
        const auto& a = array(key, name, n, 1, 100000);
        for (std::size_t i = 0; i < a.size(); ++i)
          v.reals.push_back(real(key, name + "[" + std::to_string(i) + "]", *a.get(i)));
        break;
      }
      case Type::int_list: {
        const auto& a = array(key, name, n, 1, 100000);
        for (std::size_t i = 0; i < a.size(); ++i)
          v.ints.push_back(integer(key, name + "[" + std::to_string(i) + "]", *a.get(i)));
        break;
      }
      case Type::pair_list: {
        const auto& a = array(key, name, n, 1, 100000);
        for (std::size_t i = 0; i < a.size(); ++i) {
          std::string ni = name + "[" + std::to_string(i) + "]";
          const auto& p = array(key, ni, *a.get(i), 2, 2, "a pair [x, y]");
          v.pairs.push_back({real(key, ni + "[0]", *p.get(0)), real(key, ni + "[1]", *p.get(1))});
        }
        break;
      }
    }
    return v;
  }

 private:
  std::string source_, no_position_;

  static std::string unit_suffix(const Key& key) {
    return key.unit == "-" ? std::string() : " [" + std::string(key.unit) + "]";
  }

  [[noreturn]] void wrong_type(const Key&, const std::string& name, const toml::node& n,
                               const std::string& expected) const {
    fail(&n,
         name + " = " + render(n) + " has the wrong type (" + std::string(type_name(n)) + "): expected " + expected);
  }

  void check_range(const Key& key, const std::string& name, const toml::node& n, double x, bool integral) const {
    if (!key.range.contains(x))
      fail(&n, name + " = " + render(n) + " is out of range: must be " + (integral ? "an integer " : "") +
                   key.range.phrase() + unit_suffix(key));
  }

  double real(const Key& key, const std::string& name, const toml::node& n) const {
    double x = 0;
    if (auto i = n.as_integer()) {
      x = static_cast<double>(i->get());
    } else if (auto f = n.as_floating_point()) {
      x = f->get();
      if (!std::isfinite(x))
        fail(&n, name + " = " + render(n) + " is not finite: must be " + key.range.phrase() + unit_suffix(key));
    } else if (auto s = n.as_string()) {
      try {
        x = parse_pi_expression(s->get());
      } catch (const std::invalid_argument& e) {
        fail(&n, name + " = " + render(n) + " is not a number: " + e.what() +
                     "; expected a TOML number or a pi expression such as \"2*pi\", \"-pi\", \"pi/2\", \"4*pi*pi\"");
      }
    } else {
      wrong_type(key, name, n, "a number or a pi expression such as \"2*pi\"");
    }
    check_range(key, name, n, x, false);
    return x;
  }

  long long integer(const Key& key, const std::string& name, const toml::node& n) const {
    if (auto f = n.as_floating_point()) {
      double x = f->get();
      std::string hint = std::isfinite(x) && x == std::floor(x) && std::abs(x) < 1e15
                             ? " (write " + std::to_string(static_cast<long long>(x)) + ", without a decimal point)"
                             : "";
      fail(&n, name + " = " + render(n) + " has the wrong type (float): expected an integer" + hint);
    }
    if (!n.is_integer()) wrong_type(key, name, n, "an integer");
    long long x = n.as_integer()->get();
    check_range(key, name, n, static_cast<double>(x), true);
    return x;
  }

  const toml::array& array(const Key& key, const std::string& name, const toml::node& n, std::size_t min_size,
                           std::size_t max_size, const std::string& what = "") const {
    std::string expected = !what.empty()                 ? what
                           : key.type == Type::real_pair ? "a pair [x, y]"
                           : key.type == Type::int_pair  ? "a pair of integers [i, j]"
                                                         : "an array";
    if (!n.is_array()) wrong_type(key, name, n, expected);
    const auto& a = *n.as_array();
    if (a.size() < min_size || a.size() > max_size) {
      if (min_size == max_size)
        fail(&n, name + " = " + render(n) + " has " + std::to_string(a.size()) + " elements: expected " + expected);
      if (a.empty()) fail(&n, name + " = [] is empty: give at least " + std::to_string(min_size) + " element(s)");
      fail(&n,
           name + " has " + std::to_string(a.size()) + " elements: at most " + std::to_string(max_size) + " allowed");
    }
    return a;
  }
};

// Overrides (config_overrides.cpp).
void apply_override(toml::table& root, const std::string& text);

// ----------------------------------------------------------------------------------------
// Walking the document, context defaults and cross-field rules.

struct RingSeen {
  std::set<std::string> keys;
  const toml::node* node = nullptr;
};

struct Walk {
  RunConfig cfg;
  std::map<std::string, const toml::node*> seen;  // dotted main keys given, with their nodes
  std::vector<RingSeen> rings;
  std::optional<std::vector<double>> revolutions, times;
};

// The document's keys into a Walk (config_reader.cpp); context defaults and cross-field rules
// (config_resolve.cpp).
Walk walk(const toml::table& root, const Reader& rd);
void resolve(Walk& w, const Reader& rd);

}  // namespace kelvin::config_internal
