#pragma once
// Case files: reading a TOML case file into a RunConfig, with full validation, and the
// documentation of every key (`kelvin keys`).
//
// The keys form one table (config_schema.cpp, `schema()`): dotted name, type, default, unit,
// allowed range or choices, one-line description. Parsing, validation messages, the Markdown
// key reference and the canonical JSON of a resolved configuration are all driven by it.
// The implementation, one job a file: config_schema.cpp (the key table, its look-ups, `kelvin
// keys`), config_text.cpp (the text helpers of the messages), config_reader.cpp (TOML text ->
// RunConfig: the value reader, the walk of the document, load/parse), config_overrides.cpp
// (--set), config_resolve.cpp (context defaults and cross-field rules), config_validate.cpp
// (validate_config on a typed configuration), config_io.cpp (canonical JSON, hash, names);
// what they share is io/config_internal.hpp.
//
// Numbers may be TOML numbers or short strings with pi: an optional leading minus, then
// numbers and `pi` joined by `*` and `/` ("2*pi", "-pi", "4*pi*pi", "pi/2", "0.5*pi").
// Every error is a ConfigError whose message names the source, the dotted key and what is
// allowed, e.g.  two_vortex.toml:31: time.dt = -0.01 is out of range: must be > 0 [time]
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "solver/core/config.hpp"

namespace kelvin {

// Invalid case file, override or value. what() is the complete, user-facing message.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Read and validate `file`, apply the overrides ("key=value", value in TOML syntax, e.g.
// "time.dt=0.005", "output.revolutions=[3]", "method.name=sph", "rings[0].M=800") first.
// Throws ConfigError for a missing, unreadable, non-regular, empty or oversized file
// (limit 1 MiB) and for everything parse_config rejects.
RunConfig load_config(const std::filesystem::path& file, const std::vector<std::string>& overrides = {});

// Same from text; source_name labels messages (normally the file name) and its stem is the
// default case.name.
RunConfig parse_config(std::string_view toml_text, std::string_view source_name,
                       const std::vector<std::string>& overrides = {});

// Check a configuration built in code (not read from a file) by the same rules as a case file:
// ranges, finiteness, whole-step output times, cross-field rules. The typed values are checked
// directly, through the key table's accessors (no document is written and parsed again), with
// the messages a case file gets, labelled "configuration". Throws ConfigError.
void validate_config(const RunConfig& cfg);

// Evaluate a number written as a pi expression ("2*pi", "-pi/2", "4*pi*pi", "0.5"). Throws
// std::invalid_argument with the reason when the text is not of that form or is not finite.
double parse_pi_expression(std::string_view text);

// The candidate closest to `given` by edit distance (dotted names compared whole and by their
// last component), or "" when none is close enough to be a useful suggestion.
std::string closest_name(std::string_view given, const std::vector<std::string>& candidates);

// One documented key, as listed by `kelvin keys`. Ring keys are named "rings[].key".
struct KeyDoc {
  std::string name;              // dotted name, e.g. "time.dt"
  std::string type;              // "real", "integer", "string", "boolean", "[x, y]", "array of real", ...
  std::string default_text;      // a value ("0.01", "2*pi", "\"hpm\"") or a rule ("[-L/2, -L/2]")
  bool default_is_value = true;  // default_text is a value that may be written in a case file
  std::string unit;
  std::string allowed;  // "> 0", "integer [2, 8192]", "\"hpm\", \"sph\"", ...
  std::string doc;
};
std::vector<KeyDoc> config_keys();

// The key reference as Markdown: notes on syntax and cross-field rules, then one table row per key.
std::string config_keys_markdown();

// The resolved configuration as JSON, sections and keys as in the case file (output times in
// time units under output.times). nlohmann::json orders object keys, so dump() is canonical.
nlohmann::json config_to_json(const RunConfig& cfg);

// 16 hex digits: FNV-1a 64 of config_to_json(cfg).dump().
std::string config_hash(const RunConfig& cfg);

// Names used in case files for the enumerations.
std::string_view to_string(MethodKind k);
std::string_view to_string(SphKernelKind k);
std::string_view to_string(InitialKind k);
std::string_view to_string(RingShape k);

// Integrator names accepted by time.integrator.
const std::vector<std::string>& integrator_names();

}  // namespace kelvin
