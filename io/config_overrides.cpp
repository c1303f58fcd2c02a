// Overrides: "--set key=value" merged into the parsed document before validation.
#include "io/config_internal.hpp"

#include <algorithm>
#include <charconv>

namespace kelvin {
namespace config_internal {

std::string expected_text(const Key& k) {
  switch (k.type) {
    case Type::real: return "a number";
    case Type::integer: return "an integer";
    case Type::boolean: return "true or false";
    case Type::string: return "a string";
    case Type::choice: return "one of " + k.choices_text();
    case Type::real_pair: return "a pair [x, y]";
    case Type::int_pair: return "a pair of integers [i, j]";
    case Type::real_list: return "an array of numbers, e.g. [1, 2]";
    case Type::int_list: return "an array of integers, e.g. [100, 200]";
    case Type::pair_list: return "an array of pairs, e.g. [[0, 0], [1, 0]]";
  }
  return "a value";
}

// ----------------------------------------------------------------------------------------
// Overrides: "--set key=value" merged into the parsed document before validation.

void apply_override(toml::table& root, const std::string& text) {
  const std::string ctx = "--set " + text;
  auto eq = text.find('=');
  if (eq == std::string::npos || trim(text.substr(0, eq)).empty())
    throw ConfigError(ctx + ": expected key=value, e.g. time.dt=0.005 or method.name=sph");
  const std::string key = trim(text.substr(0, eq));
  const std::string value = trim(text.substr(eq + 1));
  if (value.find_first_of("\r\n") != std::string::npos) throw ConfigError(ctx + ": the value must be on one line");
  if (value.empty()) throw ConfigError(ctx + ": the value is empty");

  // Split the key: "section.name", "rings[i].name", "rings.i.name", or "rings" (all rings).
  std::string section, name;
  std::optional<std::size_t> ring_index;
  const Key* spec = nullptr;
  if (key == "rings") {
    section = "rings";
  } else if (key.rfind("rings[", 0) == 0 || key.rfind("rings.", 0) == 0) {
    section = "rings";
    std::string rest = key.substr(6);
    std::size_t close = key[5] == '[' ? rest.find(']') : rest.find('.');
    std::string idx = rest.substr(0, close);
    std::size_t i = 0;
    auto r = std::from_chars(idx.data(), idx.data() + idx.size(), i);
    if (close == std::string::npos || idx.empty() || r.ec != std::errc() || r.ptr != idx.data() + idx.size())
      throw ConfigError(ctx + ": a ring key is written rings[i].key, e.g. rings[0].M=800");
    ring_index = i;
    name = rest.substr(close + 1);
    if (key[5] == '[') {
      if (name.empty() || name[0] != '.')
        throw ConfigError(ctx + ": a ring key is written rings[i].key, e.g. rings[0].M=800");
      name = name.substr(1);
    }
    spec = find_key("rings", name);
    if (!spec) throw ConfigError(ctx + ": " + unknown_key_message(key, ring_candidates(i)));
  } else {
    auto dot = key.find('.');
    if (dot != std::string::npos) {
      section = key.substr(0, dot);
      name = key.substr(dot + 1);
    }
    spec = section == "rings" ? nullptr : find_key(section, name);
    if (!spec) throw ConfigError(ctx + ": " + unknown_key_message(key, main_candidates()));
  }

  // The value in TOML syntax; a bare word is taken as a string for string, choice and real keys
  // (so method.name=sph and domain.L=2*pi work without shell-quoted TOML quotes).
  toml::table parsed;
  try {
    const std::string doc = "v = " + value + "\n";
    parsed = toml::parse(std::string_view(doc), std::string_view("--set"));
  } catch (const toml::parse_error& e) {
    bool bare_ok = spec && (spec->type == Type::string || spec->type == Type::choice || spec->type == Type::real);
    if (!bare_ok)
      throw ConfigError(ctx + ": the value is not valid TOML (" + std::string(e.description()) + "); expected " +
                        (spec ? expected_text(*spec) : std::string("an array of ring tables, e.g. [{M = 100}]")));
    parsed = toml::table{};
    parsed.insert("v", value);
  }
  if (parsed.size() != 1 || !parsed.contains("v")) throw ConfigError(ctx + ": expected a single value");
  if (spec && spec->type == Type::string && !parsed.get("v")->is_string()) {  // case.name=2024 is a name
    parsed = toml::table{};
    parsed.insert("v", value);
  }
  const toml::node& v = *parsed.get("v");

  if (section == "rings" && !ring_index) {  // replace every ring: rings=[{M = 100}, ...]
    root.insert_or_assign("rings", v);
    return;
  }
  if (section == "rings") {
    toml::node* rings_node = root.get("rings");
    if (!rings_node) {
      root.insert("rings", toml::array{});
      rings_node = root.get("rings");
    }
    auto* arr = rings_node->as_array();
    if (!arr) throw ConfigError(ctx + ": rings in the file is not an array of tables ([[rings]])");
    if (*ring_index > arr->size())
      throw ConfigError(ctx + ": there are " + std::to_string(arr->size()) + " ring(s); rings[" +
                        std::to_string(arr->size()) + "] appends one, higher indices are not allowed");
    if (*ring_index == arr->size()) arr->push_back(toml::table{});
    auto* t = arr->get(*ring_index)->as_table();
    if (!t) throw ConfigError(ctx + ": rings[" + std::to_string(*ring_index) + "] is not a table");
    t->insert_or_assign(name, v);
    return;
  }
  toml::node* sec = root.get(section);
  if (!sec) {
    root.insert(section, toml::table{});
    sec = root.get(section);
  }
  auto* t = sec->as_table();
  if (!t) throw ConfigError(ctx + ": [" + section + "] in the file is not a table");
  t->insert_or_assign(name, v);
}

}  // namespace config_internal
}  // namespace kelvin
