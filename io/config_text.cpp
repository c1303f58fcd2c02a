// Text helpers of the case-file messages: quoting, UTF-8, closest names, TOML values rendered.
#include "io/config_internal.hpp"
#include "io/text.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdio>

namespace kelvin {
namespace config_internal {
// ----------------------------------------------------------------------------------------
// Small text helpers.

std::string fmt_num(double x) { return text::shortest(x); }

std::string quote_str(std::string_view s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", static_cast<unsigned char>(c));
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string trim(std::string_view s) {
  auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string_view::npos) return {};
  auto e = s.find_last_not_of(" \t\r\n");
  return std::string(s.substr(b, e - b + 1));
}

// Characters (code points) of a UTF-8 string: the bytes that do not continue a sequence.
std::size_t utf8_length(std::string_view s) {
  std::size_t n = 0;
  for (char c : s) n += (static_cast<unsigned char>(c) & 0xC0) != 0x80;
  return n;
}

// Well-formed UTF-8 (no overlong forms, surrogates or code points above U+10FFFF). Names go into
// the canonical JSON, and nlohmann::json::dump throws on anything else; a file's text is checked
// by toml++, but --set values and file names are raw bytes (found by fuzz/fuzz_config.cpp).
bool valid_utf8(std::string_view s) {
  for (std::size_t i = 0; i < s.size();) {
    const auto b = static_cast<unsigned char>(s[i]);
    const std::size_t n = b < 0x80 ? 0 : (b & 0xE0) == 0xC0 ? 1 : (b & 0xF0) == 0xE0 ? 2 : (b & 0xF8) == 0xF0 ? 3 : 4;
    if (n == 4 || i + n >= s.size() + (n == 0 ? 1 : 0)) return false;
    std::uint32_t c = n == 0 ? b : b & (0x3F >> n);
    for (std::size_t k = 1; k <= n; ++k) {
      const auto cb = static_cast<unsigned char>(s[i + k]);
      if ((cb & 0xC0) != 0x80) return false;
      c = (c << 6) | (cb & 0x3F);
    }
    static constexpr std::uint32_t min_of[] = {0, 0x80, 0x800, 0x10000};
    if (c < min_of[n] || c > 0x10FFFF || (c >= 0xD800 && c <= 0xDFFF)) return false;
    i += n + 1;
  }
  return true;
}

// The character at byte `pos` of s for a message: its whole UTF-8 sequence, or "\xNN" for a byte
// that does not start one (a message must never split a character).
std::string utf8_char_at(std::string_view s, std::size_t pos) {
  const auto c = static_cast<unsigned char>(s[pos]);
  const std::size_t n = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 0;
  if (n > 0 && pos + n <= s.size() && valid_utf8(s.substr(pos, n))) return std::string(s.substr(pos, n));
  char buf[8];
  std::snprintf(buf, sizeof buf, "\\x%02x", c);
  return buf;
}

// The rule of a string value (Type::string), for the reader and the typed check alike: what
// follows "name = value" in the message when the string breaks it, else "".
std::string string_value_problem(std::string_view s) {
  if (s.empty() || utf8_length(s) > 200)
    return " is out of range: must be a non-empty string of at most 200 characters";
  for (char c : s)
    if (static_cast<unsigned char>(c) < 0x20) return " contains a control character";
  if (!valid_utf8(s)) return " is not valid UTF-8";
  return {};
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      std::size_t sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string leaf(std::string_view dotted) {
  auto p = dotted.rfind('.');
  return std::string(p == std::string_view::npos ? dotted : dotted.substr(p + 1));
}
std::string head(std::string_view dotted) {
  auto p = dotted.find('.');
  return std::string(p == std::string_view::npos ? std::string_view{} : dotted.substr(0, p));
}

// Closest candidate by edit distance (case-insensitive), comparing whole dotted names and, with
// a penalty of one for a different section, the last components ("dt" -> "time.dt").
std::string closest(std::string_view given, const std::vector<std::string>& candidates) {
  const std::string g = lower(given), g_leaf = leaf(g), g_head = head(g);
  std::size_t best = std::numeric_limits<std::size_t>::max();
  std::string best_name;
  for (const auto& c : candidates) {
    const std::string lc = lower(c);
    std::size_t d = edit_distance(g, lc);
    std::size_t d_leaf = edit_distance(g_leaf, leaf(lc)) + (head(lc) == g_head ? 0 : 1);
    d = std::min(d, d_leaf);
    if (d < best) {
      best = d;
      best_name = c;
    }
  }
  // A suggestion that shares almost nothing with the input helps no one.
  if (best_name.empty() || best > std::max<std::size_t>(2, g_leaf.size() / 2 + 1)) return {};
  return best_name;
}

// A TOML value, rendered compactly for messages.
std::string render(const toml::node& n) {
  if (auto v = n.as_integer()) return std::to_string(v->get());
  if (auto v = n.as_floating_point()) {
    std::string t = fmt_num(v->get());
    if (t.find_first_of(".eEn") == std::string::npos) t += ".0";  // keep 128.0 visibly a float
    return t;
  }
  if (auto v = n.as_boolean()) return v->get() ? "true" : "false";
  if (auto v = n.as_string()) return quote_str(v->get());
  if (auto a = n.as_array()) {
    std::string out = "[";
    for (std::size_t i = 0; i < a->size(); ++i) {
      if (i) out += ", ";
      if (i == 8 && a->size() > 10) {
        out += "...";
        break;
      }
      out += render(*a->get(i));
    }
    return out + "]";
  }
  if (auto t = n.as_table()) {
    std::string out = "{";
    bool first = true;
    for (auto&& [k, v] : *t) {
      if (!first) out += ", ";
      first = false;
      out += std::string(k.str()) + " = " + render(v);
    }
    return out + "}";
  }
  return "(date/time)";
}

std::string_view type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table: return "table";
    case toml::node_type::array: return "array";
    case toml::node_type::string: return "string";
    case toml::node_type::integer: return "integer";
    case toml::node_type::floating_point: return "float";
    case toml::node_type::boolean: return "boolean";
    default: return "date/time";
  }
}

}  // namespace config_internal

using namespace config_internal;

std::string closest_name(std::string_view given, const std::vector<std::string>& candidates) {
  return closest(given, candidates);
}

}  // namespace kelvin
