// Case files: TOML text -> RunConfig. See config_io.hpp.
//
// Order of work in parse_config: TOML syntax -> --set overrides merged into the document ->
// every key checked for name, type, finiteness and range -> context defaults -> cross-field
// rules. The first problem found is thrown as a ConfigError; nothing is half-applied.
#include "io/config_internal.hpp"
#include "io/atomic_file.hpp"
#include "solver/diagnostics/stability.hpp"

#include <algorithm>
#include <charconv>
#include <filesystem>

namespace kelvin {
namespace config_internal {
Walk walk(const toml::table& root, const Reader& rd) {
  Walk w;
  const auto cands = main_candidates();
  for (auto&& [k, node] : root) {
    const std::string sec(k.str());
    if (sec == "rings") {
      auto* arr = node.as_array();
      if (!arr || (!arr->empty() && !arr->is_array_of_tables()))
        rd.fail(&node, "rings must be an array of tables: write each ring as a [[rings]] section");
      for (std::size_t i = 0; i < arr->size(); ++i) {
        const auto& t = *arr->get(i)->as_table();
        RingSpec ring;
        RingSeen rs;
        rs.node = arr->get(i);
        for (auto&& [rk, rnode] : t) {
          const std::string kn(rk.str());
          const std::string dotted = "rings[" + std::to_string(i) + "]." + kn;
          const Key* key = find_key("rings", kn);
          if (!key) rd.fail(&rnode, unknown_key_message(dotted, ring_candidates(i)));
          key->apply_ring(ring, rd.read(*key, dotted, rnode));
          rs.keys.insert(kn);
        }
        w.cfg.rings.push_back(std::move(ring));
        w.rings.push_back(std::move(rs));
      }
      continue;
    }
    if (!is_section(sec)) {
      std::string given = sec;
      if (auto* t = node.as_table(); t && !t->empty()) given += "." + std::string(t->begin()->first.str());
      rd.fail(&node, (node.is_table() ? "unknown section [" + sec + "]: " : std::string()) +
                         unknown_key_message(given, cands));
    }
    auto* t = node.as_table();
    if (!t)
      rd.fail(&node, sec + " = " + render(node) + " must be a table: write the keys under a [" + sec + "] header");
    for (auto&& [kk, vnode] : *t) {
      const std::string kn(kk.str());
      const std::string dotted = sec + "." + kn;
      const Key* key = find_key(sec, kn);
      if (!key) rd.fail(&vnode, unknown_key_message(dotted, cands));
      Value v = rd.read(*key, dotted, vnode);
      if (dotted == "output.revolutions")
        w.revolutions = v.reals;
      else if (dotted == "output.times")
        w.times = v.reals;
      else
        key->apply(w.cfg, v);
      w.seen[dotted] = &vnode;
    }
  }
  return w;
}

}  // namespace config_internal

using namespace config_internal;

// ------------------------------------------------------------------------------------------
// Public API.

double parse_pi_expression(std::string_view text) {
  // expr := ['-'] factor (('*' | '/') factor)* ; factor := number | "pi" ; blanks between tokens.
  std::size_t i = 0;
  auto skip = [&] {
    while (i < text.size() && (text[i] == ' ' || text[i] == '\t')) ++i;
  };
  auto at = [&](std::size_t pos) {  // in characters, not bytes
    return " at position " + std::to_string(utf8_length(text.substr(0, std::min(pos, text.size()))) + 1);
  };
  auto factor = [&]() -> double {
    skip();
    if (i >= text.size()) throw std::invalid_argument("expected a number or pi" + at(i) + " (end of text)");
    if (text.substr(i, 2) == "pi") {
      i += 2;
      if (i < text.size() && (std::isalnum(static_cast<unsigned char>(text[i])) || text[i] == '_' || text[i] == '.'))
        throw std::invalid_argument("unexpected character '" + utf8_char_at(text, i) + "'" + at(i));
      return std::numbers::pi;
    }
    // number: digits [. digits] [e [+-] digits], or . digits
    std::size_t b = i;
    auto digits = [&] {
      std::size_t s = i;
      while (i < text.size() && std::isdigit(static_cast<unsigned char>(text[i]))) ++i;
      return i - s;
    };
    std::size_t nd = digits();
    if (i < text.size() && text[i] == '.') {
      ++i;
      nd += digits();
    }
    if (nd == 0) {
      i = b;
      throw std::invalid_argument("expected a number or pi" + at(b) + ", found '" + utf8_char_at(text, b) + "'");
    }
    if (i < text.size() && (text[i] == 'e' || text[i] == 'E')) {
      ++i;
      if (i < text.size() && (text[i] == '+' || text[i] == '-')) ++i;
      if (digits() == 0) throw std::invalid_argument("malformed exponent" + at(i));
    }
    if (i < text.size() && (std::isalpha(static_cast<unsigned char>(text[i])) || text[i] == '_' || text[i] == '.'))
      throw std::invalid_argument("unexpected character '" + utf8_char_at(text, i) + "'" + at(i) +
                                  " (write products with '*', e.g. 2*pi)");
    std::string num(text.substr(b, i - b));
    if (num[0] == '.') num = "0" + num;
    if (num.back() == '.') num += "0";
    double x = 0;
    auto r = std::from_chars(num.data(), num.data() + num.size(), x);
    if (r.ec == std::errc::result_out_of_range) throw std::invalid_argument("number out of range" + at(b));
    if (r.ec != std::errc() || r.ptr != num.data() + num.size())
      throw std::invalid_argument("malformed number" + at(b));
    return x;
  };

  skip();
  bool negative = false;
  if (i < text.size() && text[i] == '-') {
    negative = true;
    ++i;
  }
  double value = factor();
  for (;;) {
    skip();
    if (i >= text.size()) break;
    char op = text[i];
    if (op != '*' && op != '/')
      throw std::invalid_argument("unexpected character '" + std::string(1, op) + "'" + at(i) +
                                  " (only '*' and '/' may join numbers and pi)");
    ++i;
    double f = factor();
    if (op == '/' && f == 0) throw std::invalid_argument("division by zero");
    value = op == '*' ? value * f : value / f;
  }
  if (negative) value = -value;
  if (!std::isfinite(value)) throw std::invalid_argument("the value is not finite");
  return value;
}

RunConfig parse_config(std::string_view toml_text, std::string_view source_name,
                       const std::vector<std::string>& overrides) {
  const std::string src = source_name.empty() ? std::string("<config>") : std::string(source_name);
  toml::table root;
  try {
    root = toml::parse(toml_text, src);
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    throw ConfigError(src + ":" + std::to_string(b.line) + ":" + std::to_string(b.column) +
                      ": TOML syntax error: " + std::string(e.description()));
  }
  int output_overrides = 0;
  for (const auto& ov : overrides) {
    try {
      // output.revolutions and output.times exclude each other: overriding one replaces
      // whichever of the two the file gave; giving both as overrides is still an error.
      std::string key = ov.substr(0, ov.find('='));
      key.erase(0, key.find_first_not_of(" \t"));
      key.erase(key.find_last_not_of(" \t") + 1);
      for (const auto& [mine, other] :
           {std::pair{"output.revolutions", "times"}, std::pair{"output.times", "revolutions"}})
        if (key == mine && ++output_overrides == 1)
          if (toml::table* out = root["output"].as_table()) out->erase(other);
      apply_override(root, ov);
    } catch (const ConfigError& e) { throw ConfigError(src + ": " + e.what()); }
  }
  Reader rd(src);
  Walk w = walk(root, rd);
  resolve(w, rd);
  try {
    check_time_step(w.cfg);
  } catch (const std::invalid_argument& e) { throw ConfigError(src + ": " + e.what()); }
  return w.cfg;
}
RunConfig load_config(const std::filesystem::path& file, const std::vector<std::string>& overrides) {
  const std::string name = file.string();
  std::string text;
  try {
    text = read_regular_file(file, "case file", max_file_bytes);
  } catch (const std::runtime_error& e) { throw ConfigError(e.what()); }
  if (text.find_first_not_of(" \t\r\n") == std::string::npos)
    throw ConfigError(name + ": the case file is empty (only blanks); expected a TOML case file (`kelvin keys`)");
  return parse_config(text, name, overrides);
}

}  // namespace kelvin
