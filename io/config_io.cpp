// Case files (TOML, through toml++): schema, parsing, validation, documentation, canonical JSON.
//
// One table of keys (schema(), config_schema.cpp) drives everything: each entry carries the dotted name,
// the type, the documented default, the unit, the allowed range or choices, a one-line doc,
// and two small functions that store a checked value into a RunConfig and read it back for
// config_to_json. Defaults are those of the structs in config.hpp; a few depend on other keys
// (domain.origin on L, initial.centres on the kind, rings[].sample_M on M, case.name on the
// file name) and are filled in by resolve() after all keys are read.
//
// Order of work in parse_config: TOML syntax -> --set overrides merged into the document ->
// every key checked for name, type, finiteness and range -> context defaults -> cross-field
// rules. The first problem found is thrown as a ConfigError; nothing is half-applied.
#include "io/config_internal.hpp"
#include "io/hash.hpp"

namespace kelvin {

using namespace config_internal;

nlohmann::json config_to_json(const RunConfig& cfg) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& k : schema()) {
    if (k.section == "rings" || !k.get) continue;
    nlohmann::json v = k.get(cfg);
    if (!v.is_null()) j[std::string(k.section)][std::string(k.name)] = std::move(v);
  }
  auto rings = nlohmann::json::array();
  for (const auto& r : cfg.rings) {
    nlohmann::json rj = nlohmann::json::object();
    for (const auto& k : schema()) {
      if (k.section != "rings") continue;
      nlohmann::json v = k.get_ring(r);
      if (!v.is_null()) rj[std::string(k.name)] = std::move(v);
    }
    rings.push_back(std::move(rj));
  }
  j["rings"] = std::move(rings);
  return j;
}

std::string config_hash(const RunConfig& cfg) { return fnv1a64_hex(config_to_json(cfg).dump()); }

std::string_view to_string(MethodKind k) { return k == MethodKind::hpm ? "hpm" : "sph"; }
std::string_view to_string(SphKernelKind k) {
  switch (k) {
    case SphKernelKind::wendland_c2: return "wendland_c2";
    case SphKernelKind::cubic_spline: return "cubic_spline";
    case SphKernelKind::gaussian: return "gaussian";
    case SphKernelKind::gaussian_c2: return "gaussian_c2";
  }
  return "?";
}
std::string_view to_string(InitialKind k) {
  switch (k) {
    case InitialKind::two_vortex: return "two_vortex";
    case InitialKind::gaussian_vortex: return "gaussian_vortex";
    case InitialKind::wave: return "wave";
    case InitialKind::taylor_green: return "taylor_green";
    case InitialKind::rest: return "rest";
  }
  return "?";
}
std::string_view to_string(RingShape k) { return k == RingShape::circle ? "circle" : "polyline"; }

}  // namespace kelvin
