// Case files (TOML, through toml++): schema, parsing, validation, documentation, canonical JSON.
//
// One table of keys (schema() below) drives everything: each entry carries the dotted name,
// the type, the documented default, the unit, the allowed range or choices, a one-line doc,
// and two small functions that store a checked value into a RunConfig and read it back for
// config_to_json. Defaults are those of the structs in config.hpp; a few depend on other keys
// (domain.origin on L, initial.centres on the kind, rings[].sample_M on M, case.name on the
// file name) and are filled in by resolve() after all keys are read.
//
// Order of work in parse_config: TOML syntax -> --set overrides merged into the document ->
// every key checked for name, type, finiteness and range -> context defaults -> cross-field
// rules. The first problem found is thrown as a ConfigError; nothing is half-applied.
#include "io/config_io.hpp"
#include "io/text.hpp"
#include "io/hash.hpp"
#include "io/atomic_file.hpp"
#include "solver/time/integrators.hpp"
#include "solver/diagnostics/stability.hpp"
#include "solver/sph/kernels.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <set>
#include <sstream>
#include <system_error>

#include <toml++/toml.h>

namespace kelvin {
namespace {

using Pair = std::array<double, 2>;
constexpr double inf = std::numeric_limits<double>::infinity();
constexpr std::uintmax_t max_file_bytes = 1u << 20;  // a case file is a page of text
constexpr double max_steps = 1e9;                    // guards against runs nobody meant
constexpr double whole_step_tolerance = 1e-9;        // output times: |t - k dt| <= 1e-9 t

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
      return x == std::floor(x) && std::abs(x) < 1e15 ? std::to_string(static_cast<long long>(x)) : kelvin::fmt_num(x);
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
Range any() { return {}; }
Range gt(double lo) { return {lo, inf, true, false}; }
Range ge(double lo) { return {lo, inf, false, false}; }
Range in(double lo, double hi) { return {lo, hi, false, false}; }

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

nlohmann::json pair_json(double a, double b) { return nlohmann::json::array({a, b}); }
nlohmann::json pairs_json(const std::vector<Pair>& v) {
  auto j = nlohmann::json::array();
  for (const auto& p : v) j.push_back(pair_json(p[0], p[1]));
  return j;
}
Pair to_pair(const std::vector<double>& v) { return {v[0], v[1]}; }

// The integrator names come from the registry, so a new scheme is a valid key value at once.
const std::vector<std::string> k_integrators = [] {
  std::vector<std::string> names;
  for (const auto& it : integrator_registry()) names.emplace_back(it.name);
  return names;
}();

// time.integrator: the choices and their documentation from the registry, so that a scheme
// kept as a negative control is listed with its label.
std::vector<std::string_view> integrator_choices() {
  std::vector<std::string_view> out;
  for (const auto& it : integrator_registry()) out.push_back(it.name);
  return out;
}
const std::string k_integrator_doc = [] {
  std::string doc = "The time integrator (solver/time/integrators.hpp):";
  for (const auto& it : integrator_registry())
    doc += " \"" + std::string(it.name) + "\": " + std::string(it.description) + (it.control ? "" : ".") +
           (it.control ? " (never for a real result)." : "");
  return doc;
}();

constexpr std::string_view control_doc_1 =
    "DELIBERATELY WRONG negative control (docs/method.md section 7 item 1): HPM force from a grid gradient "
    "interpolated to the particles instead of the analytic gradient of the interpolant: \"centred\" (centred "
    "differences of the smoothed grid depth g) or \"spectral\" (its exact spectral gradient i k g_hat; subtle: "
    "circulation changes only slightly); the initial velocity is balanced with the same gradient. \"off\": the "
    "correct force. Never for a real result.";
constexpr std::string_view control_doc_1_alias =
    "Alias of controls.grid_gradient: true means controls.grid_gradient = \"centred\" (DELIBERATELY WRONG, "
    "docs/method.md section 7 item 1); false leaves controls.grid_gradient as given.";
constexpr std::string_view control_doc_5 =
    "DELIBERATELY WRONG negative control (docs/method.md section 7 item 5): HPM tracers advected with the "
    "mass-weighted particle velocity u-bar(X) of eq. 3.4 (interpolated gridded momentum over interpolated "
    "gridded depth) instead of their own ODE (eq. 4.1); their velocities are set to u-bar, so C_M is computed "
    "from it. Never for a real result.";
constexpr std::string_view control_doc_6 =
    "DELIBERATELY WRONG negative control (docs/method.md section 7 item 6) unless 1: HPM interpolates and "
    "differentiates the smoothed depth with the B-spline of width scale dx (normalised by scale^-2) while it "
    "spreads with width dx, so the force is no longer -grad H (energy not conserved; circulation still is). "
    "1: the correct pair. Never for a real result.";
constexpr std::string_view control_doc_2 =
    "DELIBERATELY WRONG negative control (docs/method.md section 7 item 2): Coriolis applied explicitly inside the kick "
    "instead of exactly in the drift-rotate flow. Never for a real result.";
constexpr std::string_view control_doc_3 =
    "DELIBERATELY WRONG negative control (docs/method.md section 7 item 3): circulation from u alone, without the "
    "(f0/2) J X rotation term. Never for a real result.";
constexpr std::string_view control_doc_4 =
    "DELIBERATELY WRONG negative control (docs/method.md section 7 item 4): tracer positions wrapped into the box "
    "instead of kept unwrapped. Never for a real result.";

// The table is kept as written: one key per entry, its fields in the order of struct Key.
// clang-format off
const std::vector<Key>& schema() {
  static const std::vector<Key> keys = {
      {"case", "name", Type::string, "file name stem", "-", any(), {},
       "Label of the run in tables and file headers.",
       [](RunConfig& c, const Value& v) { c.name = v.str; },
       [](const RunConfig& c) -> nlohmann::json { return c.name; }},

      {"domain", "L", Type::real, "2*pi", "length", gt(0), {},
       "Side of the square domain.",
       [](RunConfig& c, const Value& v) { c.physics.L = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.physics.L; }},
      {"domain", "origin", Type::real_pair, "[-L/2, -L/2]", "length", any(), {},
       "Lower-left corner [x0, y0]; the domain is [x0, x0 + L) x [y0, y0 + L).",
       [](RunConfig& c, const Value& v) { c.physics.x0 = v.reals[0]; c.physics.y0 = v.reals[1]; },
       [](const RunConfig& c) { return pair_json(c.physics.x0, c.physics.y0); }},
      {"domain", "boundary", Type::choice, "\"periodic\"", "-", any(), {"periodic", "free"},
       "Doubly periodic square, or the unbounded plane (free; SPH only).",
       [](RunConfig& c, const Value& v) { c.physics.periodic = v.str == "periodic"; },
       [](const RunConfig& c) -> nlohmann::json { return c.physics.periodic ? "periodic" : "free"; }},

      {"physics", "f0", Type::real, "2*pi", "1/time", any(), {},
       "Coriolis parameter; the plane rotates at f0/2, one revolution lasts 4*pi/|f0|.",
       [](RunConfig& c, const Value& v) { c.physics.f0 = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.physics.f0; }},
      {"physics", "c0", Type::real, "4*pi*pi", "length/time^2", gt(0), {},
       "Gravity in depth units: pressure force -c0 grad h.",
       [](RunConfig& c, const Value& v) { c.physics.c0 = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.physics.c0; }},
      {"physics", "H", Type::real, "1", "length", gt(0), {},
       "Mean depth.",
       [](RunConfig& c, const Value& v) { c.physics.H = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.physics.H; }},

      {"particles", "n", Type::integer, "128", "particles per side", in(2, 8192), {},
       "Massive particles on an n x n cell-centred lattice, X = x0 + (i + 1/2) L/n.",
       [](RunConfig& c, const Value& v) { c.n_side = static_cast<int>(v.integer); },
       [](const RunConfig& c) -> nlohmann::json { return c.n_side; }},

      {"method", "name", Type::choice, "\"hpm\"", "-", any(), {"hpm", "sph"},
       "Particle method: Hamiltonian particle-mesh (periodic only) or SPH.",
       [](RunConfig& c, const Value& v) { c.method = v.str == "hpm" ? MethodKind::hpm : MethodKind::sph; },
       [](const RunConfig& c) -> nlohmann::json { return to_string(c.method); }},

      {"hpm", "grid", Type::integer, "32", "nodes per side", in(4, 8192), {},
       "HPM grid of grid x grid nodes, spacing dx = L/grid, a node on the domain corner.",
       [](RunConfig& c, const Value& v) { c.hpm.grid = static_cast<int>(v.integer); },
       [](const RunConfig& c) -> nlohmann::json { return c.hpm.grid; }},
      {"hpm", "alpha", Type::real, "2", "dx", ge(0), {},
       "Smoothing length alpha of S = (1 - alpha^2 Laplacian)^-1; 0 means no smoothing.",
       [](RunConfig& c, const Value& v) { c.hpm.alpha_dx = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.hpm.alpha_dx; }},
      {"hpm", "sort_every", Type::integer, "50", "steps", in(0, 1000000), {},
       "Steps between sorts of the massive particles by grid cell (the spread's locality; results "
       "change at round-off level only); 0 keeps the lattice order. Snapshots list particles in lattice order.",
       [](RunConfig& c, const Value& v) { c.hpm.sort_every = static_cast<int>(v.integer); },
       [](const RunConfig& c) -> nlohmann::json { return c.hpm.sort_every; }},

      {"sph", "kernel", Type::choice, "\"wendland_c2\"", "-", any(), {"wendland_c2", "cubic_spline", "gaussian", "gaussian_c2"},
       "Radial SPH kernel; support 2 hs (Wendland C2, cubic spline) or truncated at 3 hs (Gaussian: shifted to "
       "zero there, its force jumps at the cut-off; gaussian_c2: cut off with W, W' and W'' zero at 3 hs, "
       "solver/sph/kernels.hpp).",
       [](RunConfig& c, const Value& v) {
         c.sph.kernel = v.str == "wendland_c2"    ? SphKernelKind::wendland_c2
                        : v.str == "cubic_spline" ? SphKernelKind::cubic_spline
                        : v.str == "gaussian"     ? SphKernelKind::gaussian
                                                  : SphKernelKind::gaussian_c2;
       },
       [](const RunConfig& c) -> nlohmann::json { return to_string(c.sph.kernel); }},
      {"sph", "h_factor", Type::real, "1.3", "lattice spacing L/n", gt(0), {},
       "Smoothing length hs = h_factor L/n; periodic: the support must stay below L/2.",
       [](RunConfig& c, const Value& v) { c.sph.h_factor = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.sph.h_factor; }},
      {"sph", "viscosity_alpha", Type::real, "0", "-", ge(0), {},
       "Monaghan's artificial viscosity, linear term: Pi_ij = (-alpha c mu_ij + beta mu_ij^2) / h_ij for "
       "approaching pairs (mu_ij = hs u_ij.x_ij / (r^2 + 0.01 hs^2), c = sqrt(c0 h_ij), h_ij the mean depth), "
       "du_i/dt += -sum_j m_j Pi_ij grad W; applied as a forward-Euler kick V(dt/2) on each side of the "
       "integrator's step (solver/sph/sph_model.hpp). Breaks the Hamiltonian structure: energy and "
       "circulation are no longer conserved. 0 with viscosity_beta 0: none. SPH only. Typical: 1.",
       [](RunConfig& c, const Value& v) { c.sph.viscosity_alpha = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.sph.viscosity_alpha; }},
      {"sph", "viscosity_beta", Type::real, "0", "-", ge(0), {},
       "Monaghan's artificial viscosity, quadratic term beta (see sph.viscosity_alpha). Typical: 2 alpha.",
       [](RunConfig& c, const Value& v) { c.sph.viscosity_beta = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.sph.viscosity_beta; }},
      {"sph", "xsph_eps", Type::real, "0", "-", in(0, 1), {},
       "XSPH (paper section 3, footnote 1; Monaghan 1989): particles drift with (1 - eps) u_k + eps u-bar(X_k), "
       "u-bar the mass-weighted velocity of eq. 3.4 with the SPH kernel; eps = 1 is the paper's advection with "
       "u-bar, 0 plain SPH. The drift is taken by the midpoint rule inside R (solver/time/integrators.cpp). Not "
       "Hamiltonian for eps > 0. SPH only; not with the rk4 integrator.",
       [](RunConfig& c, const Value& v) { c.sph.xsph_eps = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.sph.xsph_eps; }},
      {"sph", "xsph_loop", Type::choice, "\"momentum\"", "-", any(), {"momentum", "drift", "interpolated"},
       "Under XSPH, the loop's tracers: momentum (they move like particles; C_M of their own velocity u), drift "
       "(they move like particles; C_M of the drift velocity (1 - eps) u + eps u-bar) or interpolated (they "
       "follow eq. 4.1, X' = u, the field whose circulation the paper's section 4 conserves; C_M of u).",
       [](RunConfig& c, const Value& v) {
         c.sph.xsph_loop = v.str == "drift"          ? XsphLoop::drift
                           : v.str == "interpolated" ? XsphLoop::interpolated
                                                     : XsphLoop::momentum;
       },
       [](const RunConfig& c) -> nlohmann::json {
         return c.sph.xsph_loop == XsphLoop::drift          ? "drift"
                : c.sph.xsph_loop == XsphLoop::interpolated ? "interpolated"
                                                            : "momentum";
       }},

      {"initial", "kind", Type::choice, "\"two_vortex\"", "-", any(),
       {"two_vortex", "gaussian_vortex", "wave", "taylor_green", "rest"},
       "Initial condition: PV vortices in QG balance (docs/method.md section 6), a plane inertia-gravity wave, "
       "a Taylor-Green velocity field on uniform depth, or fluid at rest.",
       [](RunConfig& c, const Value& v) {
         c.initial.kind = v.str == "two_vortex"        ? InitialKind::two_vortex
                          : v.str == "gaussian_vortex" ? InitialKind::gaussian_vortex
                          : v.str == "wave"            ? InitialKind::wave
                          : v.str == "taylor_green"    ? InitialKind::taylor_green
                                                       : InitialKind::rest;
       },
       [](const RunConfig& c) -> nlohmann::json { return to_string(c.initial.kind); }},
      {"initial", "q_amp", Type::real, "0.25", "f0 (PV units)", any(), {},
       "Vortices: PV anomaly q' = q_amp f0 sum_v G(x - c_v), G a periodised Gaussian of peak 1.",
       [](RunConfig& c, const Value& v) { c.initial.q_amp = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.initial.q_amp; }},
      {"initial", "sigma", Type::real, "0.5", "length", gt(0), {},
       "Vortices: width of the Gaussian G.",
       [](RunConfig& c, const Value& v) { c.initial.sigma = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.initial.sigma; }},
      {"initial", "centres", Type::pair_list, "[[-0.8, 0], [0.8, 0]] (two_vortex); [[0, 0]] (gaussian_vortex)",
       "length", any(), {},
       "Vortices: centres c_v as [[x, y], ...].",
       [](RunConfig& c, const Value& v) { c.initial.centres = v.pairs; },
       [](const RunConfig& c) { return pairs_json(c.initial.centres); }},
      {"initial", "balance_f0", Type::real, "0", "1/time", any(), {},
       "Vortices: the Coriolis parameter of their QG inversion and geostrophic velocity, u = (c0/balance_f0) J grad h; "
       "0: physics.f0. With physics.f0 = 0 the vortices start out of balance in a non-rotating run.",
       [](RunConfig& c, const Value& v) { c.initial.balance_f0 = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.initial.balance_f0; }},
      {"initial", "amplitude", Type::real, "1e-4", "length", any(), {},
       "Wave: depth h = H + amplitude cos(k . x); |amplitude| < H.",
       [](RunConfig& c, const Value& v) { c.initial.amplitude = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.initial.amplitude; }},
      {"initial", "mode", Type::int_pair, "[1, 0]", "wavenumber index", in(-4096, 4096), {},
       "Wave: k = 2*pi mode / L; not [0, 0].",
       [](RunConfig& c, const Value& v) {
         c.initial.mode = {static_cast<int>(v.ints[0]), static_cast<int>(v.ints[1])};
       },
       [](const RunConfig& c) -> nlohmann::json { return {c.initial.mode[0], c.initial.mode[1]}; }},
      {"initial", "U0", Type::real, "1", "length/time", any(), {},
       "Taylor-Green: u = U0 sin(kx) cos(ky), v = -U0 cos(kx) sin(ky).",
       [](RunConfig& c, const Value& v) { c.initial.U0 = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.initial.U0; }},
      {"initial", "k_mode", Type::integer, "1", "wavenumber index", in(1, 4096), {},
       "Taylor-Green: k = 2*pi k_mode / L.",
       [](RunConfig& c, const Value& v) { c.initial.k_mode = static_cast<int>(v.integer); },
       [](const RunConfig& c) -> nlohmann::json { return c.initial.k_mode; }},
      {"initial", "tracer_velocity", Type::choice, "\"automatic\"", "-", any(), {"automatic", "model", "smooth"},
       "Initial velocity of the tracers (vortex cases): \"model\" the model's own balanced field "
       "(c0/f0) J grad hbar(X, 0), as the massive particles; \"smooth\" the analytic balanced field "
       "(c0/f0) J grad h0(X) of the initial depth (the circulation theorem, paper section 4, holds for any "
       "smooth initial u(X) evolved by eq. 4.1; the SPH depth has a particle-scale ripple that makes the "
       "model's field rough between particles); \"automatic\": smooth for SPH, model for HPM. The wave, "
       "Taylor-Green and rest cases use their analytic field either way.",
       [](RunConfig& c, const Value& v) {
         c.initial.tracer_velocity = v.str == "model"    ? TracerVelocity::model
                                     : v.str == "smooth" ? TracerVelocity::smooth
                                                         : TracerVelocity::automatic;
       },
       [](const RunConfig& c) -> nlohmann::json {
         return c.initial.tracer_velocity == TracerVelocity::model    ? "model"
                : c.initial.tracer_velocity == TracerVelocity::smooth ? "smooth"
                                                                      : "automatic";
       }},

      {"rings", "shape", Type::choice, "\"circle\"", "-", any(), {"circle", "polyline"},
       "Tracer loop: a circle (centre, radius), or a closed polyline through points.",
       nullptr, nullptr,
       [](RingSpec& r, const Value& v) { r.shape = v.str == "circle" ? RingShape::circle : RingShape::polyline; },
       [](const RingSpec& r) -> nlohmann::json { return to_string(r.shape); }},
      {"rings", "centre", Type::real_pair, "[0, 0]", "length", any(), {},
       "Circle: centre [x, y].",
       nullptr, nullptr,
       [](RingSpec& r, const Value& v) { r.centre = to_pair(v.reals); },
       [](const RingSpec& r) -> nlohmann::json {
         return r.shape == RingShape::circle ? pair_json(r.centre[0], r.centre[1]) : nlohmann::json();
       }},
      {"rings", "radius", Type::real, "1", "length", gt(0), {},
       "Circle: radius; tracer m at angle 2*pi*m/M, the first on the +x axis.",
       nullptr, nullptr,
       [](RingSpec& r, const Value& v) { r.radius = v.real; },
       [](const RingSpec& r) -> nlohmann::json {
         return r.shape == RingShape::circle ? nlohmann::json(r.radius) : nlohmann::json();
       }},
      {"rings", "points", Type::pair_list, "none (required for polyline)", "length", any(), {},
       "Polyline: at least 3 vertices [[x, y], ...], closed implicitly.",
       nullptr, nullptr,
       [](RingSpec& r, const Value& v) { r.points = v.pairs; },
       [](const RingSpec& r) -> nlohmann::json {
         return r.shape == RingShape::polyline ? pairs_json(r.points) : nlohmann::json();
       }},
      {"rings", "M", Type::integer, "3200", "tracers", in(3, 10000000), {},
       "Tracers on the ring, evenly spaced.",
       nullptr, nullptr,
       [](RingSpec& r, const Value& v) { r.M = static_cast<std::size_t>(v.integer); },
       [](const RingSpec& r) -> nlohmann::json { return r.M; }},
      {"rings", "sample_M", Type::int_list, "[M]", "tracers", in(3, 10000000), {},
       "Loop resolutions reported (every M/sample_M-th tracer); each divides M; sorted ascending.",
       nullptr, nullptr,
       [](RingSpec& r, const Value& v) { r.sample_M.assign(v.ints.begin(), v.ints.end()); },
       [](const RingSpec& r) -> nlohmann::json { return r.sample_M; }},

      {"patch", "cells", Type::integer, "0", "cells per side", in(0, 1024), {},
       "Tracer patch (docs/method.md section 4): label cells per side of its finest lattice, "
       "(cells + 1)^2 zero-mass tracers moved like the rings' (patch_pv.csv); 0: no patch.",
       [](RunConfig& c, const Value& v) { c.patch.cells = static_cast<std::size_t>(v.integer); },
       [](const RunConfig& c) -> nlohmann::json { return c.patch.cells; }},
      {"patch", "origin", Type::real_pair, "[-0.5, -0.5]", "length", any(), {},
       "Tracer patch: lower-left corner [a1, a2] of the label square (labels are the positions at t = 0).",
       [](RunConfig& c, const Value& v) { c.patch.origin = to_pair(v.reals); },
       [](const RunConfig& c) { return pair_json(c.patch.origin[0], c.patch.origin[1]); }},
      {"patch", "size", Type::real, "1", "length", gt(0), {},
       "Tracer patch: side of the label square; delta a = size / cells.",
       [](RunConfig& c, const Value& v) { c.patch.size = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.patch.size; }},
      {"patch", "sample_cells", Type::int_list, "[cells]", "cells per side", in(1, 1024), {},
       "Tracer patch: label resolutions reported (every cells/sample_cells-th node); each divides patch.cells.",
       [](RunConfig& c, const Value& v) { c.patch.sample_cells.assign(v.ints.begin(), v.ints.end()); },
       [](const RunConfig& c) -> nlohmann::json { return c.patch.sample_cells; }},

      {"time", "integrator", Type::choice, "\"strang\"", "-", any(), integrator_choices(), k_integrator_doc,
       [](RunConfig& c, const Value& v) { c.integrator = v.str; },
       [](const RunConfig& c) -> nlohmann::json { return c.integrator; }},
      {"time", "dt", Type::real, "0.01", "time", gt(0), {},
       "Time step; refused above the linear stability bound of the method and integrator (solver/diagnostics/stability.hpp), "
       "with a warning above half of it.",
       [](RunConfig& c, const Value& v) { c.dt = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.dt; }},
      {"time", "allow_unstable", Type::boolean, "false", "-", any(), {},
       "Run even when time.dt is above the linear stability bound (for stability experiments).",
       [](RunConfig& c, const Value& v) { c.allow_unstable = v.boolean; },
       [](const RunConfig& c) -> nlohmann::json { return c.allow_unstable; }},

      {"output", "revolutions", Type::real_list, "none (give revolutions or times)", "revolutions (4*pi/f0)",
       gt(0), {},
       "Output times in revolutions; increasing, each a whole number of steps. Exclusive with output.times.",
       nullptr,
       [](const RunConfig&) { return nlohmann::json(); }},  // resolved into output.times
      {"output", "times", Type::real_list, "none (give revolutions or times)", "time", gt(0), {},
       "Output times; increasing, each a whole number of steps of time.dt (to 1e-9 relative).",
       nullptr,
       [](const RunConfig& c) -> nlohmann::json { return c.output_times; }},
      {"output", "diagnostics_every", Type::integer, "1", "steps", in(1, 1000000000), {},
       "Steps between rows of diagnostics.csv (t = 0 and the last step are always written).",
       [](RunConfig& c, const Value& v) { c.diagnostics_every = static_cast<int>(v.integer); },
       [](const RunConfig& c) -> nlohmann::json { return c.diagnostics_every; }},
      {"output", "checkpoint_every", Type::integer, "0", "steps", in(0, 1000000000), {},
       "Steps between checkpoints (OUT/checkpoint.bin, written atomically) that `kelvin run ... --restart` "
       "continues from to a bitwise identical result; 0: none (SIGINT/SIGTERM still write one).",
       [](RunConfig& c, const Value& v) { c.checkpoint_every = static_cast<long>(v.integer); },
       [](const RunConfig& c) -> nlohmann::json { return c.checkpoint_every; }},
      {"output", "snapshots", Type::real_list, "[] (none)", "as the output times", gt(0), {},
       "Times of field snapshots (NetCDF and gnuplot text of depth, velocity, PV, particles and tracers), "
       "in the unit of the output times (revolutions or time); each must be one of the output times.",
       [](RunConfig& c, const Value& v) { c.snapshot_times = v.reals; },
       [](const RunConfig& c) -> nlohmann::json { return c.snapshot_times; }},
      {"output", "snapshot_grid", Type::integer, "128", "nodes per side", in(4, 4096), {},
       "Plotting grid of the snapshots' gridded fields (the particles spread with the cubic B-spline).",
       [](RunConfig& c, const Value& v) { c.snapshot_grid = static_cast<int>(v.integer); },
       [](const RunConfig& c) -> nlohmann::json { return c.snapshot_grid; }},
      {"output", "pv", Type::boolean, "true", "-", any(), {},
       "PV diagnostics of the mass-weighted velocity u-bar (eq. 3.4; a noise and resolution diagnostic, not the "
       "conserved field: see [patch]) at t = 0 and every output time (pv.csv, pv_loops.csv): its drift, "
       "enstrophies, the Stokes check and the particles inside each loop.",
       [](RunConfig& c, const Value& v) { c.pv = v.boolean; },
       [](const RunConfig& c) -> nlohmann::json { return c.pv; }},
      {"output", "pv_grid", Type::integer, "0", "nodes per side", in(0, 8192), {},
       "Grid of the PV diagnostics: 0 (the HPM grid, hpm.grid, also for SPH runs) or at least 4. Periodic domains only.",
       [](RunConfig& c, const Value& v) { c.pv_grid = static_cast<int>(v.integer); },
       [](const RunConfig& c) -> nlohmann::json { return c.pv_grid; }},

      {"controls", "grid_gradient", Type::choice, "\"off\"", "-", any(), {"off", "centred", "spectral"}, control_doc_1,
       [](RunConfig& c, const Value& v) {
         c.controls.grid_gradient = v.str == "centred"  ? GridGradient::centred
                                    : v.str == "spectral" ? GridGradient::spectral
                                                          : GridGradient::off;
       },
       [](const RunConfig& c) -> nlohmann::json {
         return c.controls.grid_gradient == GridGradient::centred    ? "centred"
                : c.controls.grid_gradient == GridGradient::spectral ? "spectral"
                                                                     : "off";
       }},
      // Applied in resolve(), after every other key (an alias must not depend on key order).
      {"controls", "grid_gradient_force", Type::boolean, "false", "-", any(), {}, control_doc_1_alias,
       [](RunConfig&, const Value&) {},
       [](const RunConfig& c) -> nlohmann::json { return c.controls.grid_gradient == GridGradient::centred; }},
      {"controls", "explicit_coriolis", Type::boolean, "false", "-", any(), {}, control_doc_2,
       [](RunConfig& c, const Value& v) { c.controls.explicit_coriolis = v.boolean; },
       [](const RunConfig& c) -> nlohmann::json { return c.controls.explicit_coriolis; }},
      {"controls", "circulation_without_rotation", Type::boolean, "false", "-", any(), {}, control_doc_3,
       [](RunConfig& c, const Value& v) { c.controls.circulation_without_rotation = v.boolean; },
       [](const RunConfig& c) -> nlohmann::json { return c.controls.circulation_without_rotation; }},
      {"controls", "wrap_tracers", Type::boolean, "false", "-", any(), {}, control_doc_4,
       [](RunConfig& c, const Value& v) { c.controls.wrap_tracers = v.boolean; },
       [](const RunConfig& c) -> nlohmann::json { return c.controls.wrap_tracers; }},
      {"controls", "tracers_follow_mean_velocity", Type::boolean, "false", "-", any(), {}, control_doc_5,
       [](RunConfig& c, const Value& v) { c.controls.tracers_follow_mean_velocity = v.boolean; },
       [](const RunConfig& c) -> nlohmann::json { return c.controls.tracers_follow_mean_velocity; }},
      {"controls", "force_kernel_scale", Type::real, "1", "-", in(1, 2), {}, control_doc_6,
       [](RunConfig& c, const Value& v) { c.controls.force_kernel_scale = v.real; },
       [](const RunConfig& c) -> nlohmann::json { return c.controls.force_kernel_scale; }},
  };
  return keys;
}
// clang-format on

const Key* find_key(std::string_view section, std::string_view name) {
  for (const auto& k : schema())
    if (k.section == section && k.name == name) return &k;
  return nullptr;
}

bool is_section(std::string_view s) {
  for (const auto& k : schema())
    if (k.section == s) return true;
  return false;
}

// Candidate names for suggestions: every top-level dotted key, or, inside [[rings]] number i,
// "rings[i].key".
std::vector<std::string> main_candidates() {
  std::vector<std::string> out;
  for (const auto& k : schema())
    if (k.section != "rings") out.push_back(std::string(k.section) + "." + std::string(k.name));
  return out;
}
std::vector<std::string> ring_candidates(std::size_t i) {
  std::vector<std::string> out;
  for (const auto& k : schema())
    if (k.section == "rings") out.push_back("rings[" + std::to_string(i) + "]." + std::string(k.name));
  return out;
}

std::string unknown_key_message(std::string_view given, const std::vector<std::string>& candidates) {
  std::string msg = "unknown key '" + std::string(given) + "'";
  std::string s = closest(given, candidates);
  if (!s.empty()) return msg + " (did you mean '" + s + "'?)";
  // Nothing close: list the keys of the section if the section exists, otherwise the sections.
  std::string sec = head(given);
  if (sec.rfind("rings[", 0) == 0) sec = "rings";
  std::string list;
  if (is_section(sec)) {
    for (const auto& k : schema())
      if (k.section == sec) list += (list.empty() ? "" : ", ") + std::string(k.name);
    return msg + "; valid keys in [" + sec + "]: " + list;
  }
  std::set<std::string> seen;
  for (const auto& k : schema())
    if (seen.insert(std::string(k.section)).second) list += (list.empty() ? "" : ", ") + std::string(k.section);
  return msg + "; valid sections: " + list;
}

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

std::string default_name(std::string_view source) {
  std::string stem = std::filesystem::path(std::string(source)).stem().string();
  if (stem.empty() || utf8_length(stem) > 200) return "case";
  for (char c : stem)
    if (static_cast<unsigned char>(c) < 0x20) return "case";
  if (!valid_utf8(stem)) return "case";
  return stem;
}

void resolve(Walk& w, const Reader& rd) {
  RunConfig& c = w.cfg;
  const std::string& src = rd.source();
  auto node_of = [&](const std::string& k) -> const toml::node* {
    auto it = w.seen.find(k);
    return it == w.seen.end() ? nullptr : it->second;
  };
  auto fail_at = [&](const std::string& k, const std::string& msg) {
    const toml::node* n = node_of(k);
    throw ConfigError((n ? rd.where(n) : src) + ": " + msg);
  };

  // Context-dependent defaults.
  if (!w.seen.count("case.name")) c.name = default_name(src);
  if (!w.seen.count("domain.origin")) c.physics.x0 = c.physics.y0 = -c.physics.L / 2;
  if (!w.seen.count("initial.centres")) {
    if (c.initial.kind == InitialKind::gaussian_vortex)
      c.initial.centres = {{0.0, 0.0}};
    else
      c.initial.centres = InitialOptions{}.centres;
  }

  const std::string method = std::string(to_string(c.method));
  const std::string kind = std::string(to_string(c.initial.kind));
  const std::string boundary = c.physics.periodic ? "periodic" : "free";

  // Method and domain.
  if (c.method == MethodKind::hpm && !c.physics.periodic)
    fail_at("domain.boundary",
            "method.name = \"hpm\" requires domain.boundary = \"periodic\" (HPM smooths on a "
            "periodic FFT grid); got \"free\" (use method.name = \"sph\" for the unbounded plane)");
  if (c.method == MethodKind::sph && c.physics.periodic) {
    const double hs = c.sph.h_factor * c.physics.L / c.n_side;
    const double reach = sph::kernel_support(c.sph.kernel);
    if (!(reach * hs < c.physics.L / 2)) {
      fail_at("sph.h_factor",
              "sph.h_factor = " + fmt_num(c.sph.h_factor) + " gives an SPH kernel support " + fmt_num(reach) +
                  " hs = " + fmt_num(reach * hs) + " (hs = h_factor L/particles.n = " + fmt_num(hs) +
                  ") which is not below L/2 = " + fmt_num(c.physics.L / 2) +
                  ", as the periodic minimum-image sum requires: lower sph.h_factor or raise particles.n");
    }
  }
  if (c.pv_grid > 0 && c.pv_grid < 4)
    fail_at("output.pv_grid", "output.pv_grid = " + std::to_string(c.pv_grid) +
                                  " is out of range: 0 (the HPM grid) or at least 4 nodes per side");
  // The alias controls.grid_gradient_force = true stands for controls.grid_gradient = "centred".
  if (const toml::node* n = node_of("controls.grid_gradient_force"); n && n->value_or(false)) {
    if (c.controls.grid_gradient == GridGradient::spectral)
      fail_at("controls.grid_gradient_force",
              "controls.grid_gradient_force = true (an alias of controls.grid_gradient = \"centred\") conflicts "
              "with controls.grid_gradient = \"spectral\": set only controls.grid_gradient");
    c.controls.grid_gradient = GridGradient::centred;
  }
  if (c.controls.grid_gradient != GridGradient::off && c.method != MethodKind::hpm) {
    const std::string k = node_of("controls.grid_gradient") ? "controls.grid_gradient" : "controls.grid_gradient_force";
    fail_at(k, k + " (a grid-gradient force, \"" +
                   std::string(c.controls.grid_gradient == GridGradient::centred ? "centred" : "spectral") +
                   "\") requires method.name = \"hpm\" (it breaks the HPM force); got \"" + method + "\"");
  }
  if (c.sph.viscous() && c.method != MethodKind::sph)
    fail_at(c.sph.viscosity_alpha != 0 ? "sph.viscosity_alpha" : "sph.viscosity_beta",
            "artificial viscosity (sph.viscosity_alpha, sph.viscosity_beta) requires method.name = \"sph\"");
  if (c.sph.xsph_eps != 0.0 && c.method != MethodKind::sph)
    fail_at("sph.xsph_eps", "sph.xsph_eps = " + fmt_num(c.sph.xsph_eps) +
                                " (XSPH) requires method.name = \"sph\"; got \"" + method + "\" (use 0)");
  if (c.sph.xsph_eps != 0.0 && c.integrator == "rk4")
    fail_at("sph.xsph_eps", "sph.xsph_eps = " + fmt_num(c.sph.xsph_eps) +
                                " (XSPH) moves the positions inside the drift sub-flow, which time.integrator = \"rk4\" "
                                "does not have: use \"strang\", \"yoshida\" or \"verlet\"");
  if (c.controls.tracers_follow_mean_velocity && c.method != MethodKind::hpm)
    fail_at("controls.tracers_follow_mean_velocity",
            "controls.tracers_follow_mean_velocity = true requires method.name = \"hpm\" (u-bar is spread on the "
            "HPM grid); got \"" +
                method + "\"");
  if (c.controls.force_kernel_scale != 1.0 && c.method != MethodKind::hpm)
    fail_at("controls.force_kernel_scale",
            "controls.force_kernel_scale = " + fmt_num(c.controls.force_kernel_scale) +
                " requires method.name = \"hpm\" (it breaks the HPM force's B-spline pair); got \"" + method +
                "\" (use 1 for SPH)");
  if (c.controls.force_kernel_scale != 1.0 && c.controls.grid_gradient != GridGradient::off)
    fail_at("controls.force_kernel_scale",
            "controls.force_kernel_scale = " + fmt_num(c.controls.force_kernel_scale) +
                " cannot be combined with a grid-gradient force (controls.grid_gradient = \"" +
                std::string(c.controls.grid_gradient == GridGradient::centred ? "centred" : "spectral") +
                "\"): both replace the HPM force; choose one");

  // Initial condition.
  if ((c.initial.kind == InitialKind::two_vortex || c.initial.kind == InitialKind::gaussian_vortex) &&
      c.physics.f0 == 0 && c.initial.balance_f0 == 0)
    fail_at("physics.f0", "initial.kind = \"" + kind +
                              "\" requires physics.f0 != 0 (the vortices are in quasi-geostrophic balance, "
                              "u = (c0/f0) J grad h) or initial.balance_f0 != 0; got physics.f0 = 0");
  if ((c.initial.kind == InitialKind::two_vortex || c.initial.kind == InitialKind::gaussian_vortex ||
       c.initial.kind == InitialKind::wave) &&
      !c.physics.periodic)
    fail_at("domain.boundary", "initial.kind = \"" + kind +
                                   "\" requires domain.boundary = \"periodic\" (its depth is a Fourier series on "
                                   "the periodic square); got \"free\" (use \"taylor_green\" or \"rest\" there)");
  if (c.initial.kind == InitialKind::wave) {
    if (!(std::abs(c.initial.amplitude) < c.physics.H))
      fail_at("initial.amplitude", "initial.amplitude = " + fmt_num(c.initial.amplitude) +
                                       " must satisfy |amplitude| < physics.H = " + fmt_num(c.physics.H) +
                                       " for initial.kind = \"wave\" (the depth must stay positive)");
    if (c.initial.mode[0] == 0 && c.initial.mode[1] == 0)
      fail_at("initial.mode",
              "initial.mode = [0, 0] is not a wave: give a non-zero wavenumber index for initial.kind = \"wave\"");
  }

  // Rings.
  for (std::size_t i = 0; i < c.rings.size(); ++i) {
    RingSpec& r = c.rings[i];
    const RingSeen& rs = w.rings[i];
    const std::string p = "rings[" + std::to_string(i) + "]";
    const std::string at = rd.where(rs.node);
    if (r.shape == RingShape::polyline) {
      if (!rs.keys.count("points")) throw ConfigError(at + ": " + p + ".points is required for shape = \"polyline\"");
      if (rs.keys.count("radius") || rs.keys.count("centre"))
        throw ConfigError(at + ": " + p + "." + (rs.keys.count("radius") ? "radius" : "centre") +
                          " is only for shape = \"circle\"; a polyline is given by " + p + ".points");
      if (r.points.size() < 3)
        throw ConfigError(at + ": " + p + ".points has " + std::to_string(r.points.size()) +
                          " vertices: a closed polyline needs at least 3");
      for (std::size_t j = 0; j < r.points.size(); ++j) {
        const auto& a = r.points[j];
        const auto& b = r.points[(j + 1) % r.points.size()];
        if (a == b)
          throw ConfigError(at + ": " + p + ".points[" + std::to_string(j) +
                            "] and its successor coincide: "
                            "consecutive vertices must differ");
      }
    } else if (rs.keys.count("points")) {
      throw ConfigError(at + ": " + p + ".points is only for shape = \"polyline\" (this ring is a circle)");
    }
    if (!rs.keys.count("sample_M")) r.sample_M = {r.M};
    std::sort(r.sample_M.begin(), r.sample_M.end());
    for (std::size_t j = 0; j < r.sample_M.size(); ++j) {
      if (j > 0 && r.sample_M[j] == r.sample_M[j - 1])
        throw ConfigError(at + ": " + p + ".sample_M lists " + std::to_string(r.sample_M[j]) + " twice");
      if (r.M % r.sample_M[j] != 0)
        throw ConfigError(at + ": " + p + ".sample_M = " + std::to_string(r.sample_M[j]) + " does not divide " + p +
                          ".M = " + std::to_string(r.M) +
                          ": each sample_M must divide M (the loop is sub-sampled every M/sample_M-th tracer)");
    }
  }

  // Tracer patch.
  if (c.patch.cells == 0) {
    if (!c.patch.sample_cells.empty())
      fail_at("patch.sample_cells", "patch.sample_cells is given but patch.cells = 0 (no patch): set patch.cells >= 1");
  } else {
    if (c.patch.sample_cells.empty()) c.patch.sample_cells = {c.patch.cells};
    std::sort(c.patch.sample_cells.begin(), c.patch.sample_cells.end());
    for (std::size_t j = 0; j < c.patch.sample_cells.size(); ++j) {
      const std::size_t s = c.patch.sample_cells[j];
      if (j > 0 && s == c.patch.sample_cells[j - 1])
        fail_at("patch.sample_cells", "patch.sample_cells lists " + std::to_string(s) + " twice");
      if (c.patch.cells % s != 0)
        fail_at("patch.sample_cells",
                "patch.sample_cells = " + std::to_string(s) +
                    " does not divide patch.cells = " + std::to_string(c.patch.cells) +
                    ": each must divide it (the lattice is sub-sampled every cells/sample_cells-th node)");
    }
  }

  // Output times.
  if (w.revolutions && w.times)
    throw ConfigError(src + ": output.revolutions and output.times are both given: give exactly one of them");
  if (!w.revolutions && !w.times)
    throw ConfigError(src +
                      ": output: give exactly one of output.revolutions (in revolutions 4*pi/f0) or "
                      "output.times (in time units)");
  const std::string out_key = w.revolutions ? "output.revolutions" : "output.times";
  const std::vector<double>& given = w.revolutions ? *w.revolutions : *w.times;
  if (w.revolutions && c.physics.f0 == 0)
    fail_at(out_key,
            "output.revolutions requires physics.f0 != 0 (a revolution lasts 4*pi/f0); "
            "give output.times instead");
  const double scale = w.revolutions ? c.physics.revolution_period() : 1.0;
  c.output_times.clear();
  for (std::size_t j = 0; j < given.size(); ++j) {
    const std::string nj = out_key + "[" + std::to_string(j) + "] = " + fmt_num(given[j]);
    if (j > 0 && !(given[j] > given[j - 1]))
      fail_at(out_key, out_key + " must be strictly increasing: " + nj + " follows " + fmt_num(given[j - 1]));
    const double t = given[j] * scale;
    const double steps = t / c.dt;
    const double k = std::round(steps);
    if (!std::isfinite(t) || !(k >= 1) || std::abs(t - k * c.dt) > whole_step_tolerance * t)
      fail_at(out_key, nj + (w.revolutions ? " (t = " + fmt_num(t) + ")" : "") +
                           " is not a whole number of steps of time.dt = " + fmt_num(c.dt) + " (" + fmt_num(steps) +
                           " steps; must be a positive integer to 1e-9 relative)");
    if (k > max_steps)
      fail_at(out_key, nj + " needs " + fmt_num(k) + " steps of time.dt = " + fmt_num(c.dt) + ": at most " +
                           fmt_num(max_steps) + " steps are allowed");
    c.output_times.push_back(t);
  }
  // Snapshots: in the unit of the output times, each one of them.
  for (std::size_t j = 0; j < c.snapshot_times.size(); ++j) {
    const double t = c.snapshot_times[j] * scale;
    const bool found = std::any_of(c.output_times.begin(), c.output_times.end(), [&](double o) {
      return std::abs(o - t) <= whole_step_tolerance * std::max(1.0, o);
    });
    if (!found)
      fail_at("output.snapshots", "output.snapshots[" + std::to_string(j) + "] = " + fmt_num(c.snapshot_times[j]) +
                                      " is not one of the output times (" + out_key + ")");
    c.snapshot_times[j] = t;
  }
  if (!c.snapshot_times.empty() && !c.physics.periodic)
    fail_at("output.snapshots", "output.snapshots needs a periodic domain (the gridded fields are periodic)");
}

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

// A documented default that is itself a value ("0.01", "2*pi", "\"hpm\"") rather than a rule.
bool is_value_text(std::string_view text) {
  try {
    parse_pi_expression(text);
    return true;
  } catch (const std::invalid_argument&) {}
  try {
    const std::string doc = "v = " + std::string(text) + "\n";
    toml::table t = toml::parse(std::string_view(doc), std::string_view("default"));
    return !t.empty();
  } catch (const toml::parse_error&) { return false; }
}

}  // namespace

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

std::vector<KeyDoc> config_keys() {
  std::vector<KeyDoc> out;
  for (const auto& k : schema()) {
    std::string type;
    switch (k.type) {
      case Type::real: type = "real"; break;
      case Type::integer: type = "integer"; break;
      case Type::boolean: type = "boolean"; break;
      case Type::string: type = "string"; break;
      case Type::choice: type = "string"; break;
      case Type::real_pair: type = "[x, y]"; break;
      case Type::int_pair: type = "[i, j] integers"; break;
      case Type::real_list: type = "array of reals"; break;
      case Type::int_list: type = "array of integers"; break;
      case Type::pair_list: type = "array of [x, y]"; break;
    }
    out.push_back({k.dotted(), type, std::string(k.default_text), is_value_text(k.default_text), std::string(k.unit),
                   k.allowed_text(), std::string(k.doc)});
  }
  return out;
}

std::string config_keys_markdown() {
  std::ostringstream o;
  o << "# Case-file keys\n\n"
       "A case file is TOML. Sections and keys are listed below; any other key is an error (the closest\n"
       "valid key is suggested). `kelvin run CASE --set key=value` overrides a key before validation\n"
       "(value in TOML syntax; a bare word is taken as a string, e.g. `--set method.name=sph`;\n"
       "ring keys as `--set rings[0].M=800`, index = number of rings appends one).\n\n"
       "- Real numbers may be TOML numbers or strings with pi: an optional leading minus, then numbers and\n"
       "  `pi` joined by `*` and `/`, e.g. `\"2*pi\"`, `\"-pi\"`, `\"4*pi*pi\"`, `\"pi/2\"`. NaN and infinity are rejected.\n"
       "- Integers must be written without a decimal point.\n"
       "- Exactly one of `output.revolutions` and `output.times` is required; the times must increase and each\n"
       "  be a whole number of steps of `time.dt` (to 1e-9 relative).\n"
       "- Cross-field rules: `method.name = \"hpm\"` requires `domain.boundary = \"periodic\"`; `two_vortex` and\n"
       "  `gaussian_vortex` require `physics.f0 != 0` or `initial.balance_f0 != 0`, `output.revolutions` requires\n"
       "  `physics.f0 != 0`; periodic SPH needs the kernel\n"
       "  support (2 hs, Gaussian 3 hs, hs = h_factor L/n) below L/2; `wave` needs |amplitude| < H and a\n"
       "  non-zero mode; every initial state needs a depth h0 > 0 (and finite) at every particle (checked when the lattice is\n  built, before any step: the vortices fail it when `initial.q_amp` is too large for physics.H); the vortices and the wave need a periodic domain; each `rings[].sample_M` divides `rings[].M`; `controls.grid_gradient` (and its alias `grid_gradient_force`), `controls.tracers_follow_mean_velocity` and `controls.force_kernel_scale` are HPM only; `sph.viscosity_alpha`, `sph.viscosity_beta` and `sph.xsph_eps` SPH only (XSPH not with `time.integrator = \"rk4\"`); a grid-gradient force and a kernel scale other than 1 exclude each other.\n"
       "- Keys of the other initial conditions are accepted and ignored (so `--set initial.kind=...` works).\n"
       "- `[[rings]]` may repeat; without it the run has no tracer loops. Revolution = 4*pi/|f0|.\n"
       "- The `controls` keys are DELIBERATELY WRONG negative controls (docs/method.md section 7): never for a real result.\n\n"
       "| Key | Type | Default | Unit | Allowed | Description |\n"
       "|---|---|---|---|---|---|\n";
  auto cell = [](std::string s) {
    std::string out;
    for (char c : s) out += c == '|' ? std::string("\\|") : std::string(1, c);
    return out;
  };
  for (const auto& k : config_keys())
    o << "| `" << k.name << "` | " << cell(k.type) << " | "
      << (k.default_is_value ? "`" + cell(k.default_text) + "`" : cell(k.default_text)) << " | " << cell(k.unit)
      << " | " << cell(k.allowed) << " | " << cell(k.doc) << " |\n";
  return o.str();
}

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

const std::vector<std::string>& integrator_names() { return k_integrators; }

std::string closest_name(std::string_view given, const std::vector<std::string>& candidates) {
  return closest(given, candidates);
}

}  // namespace kelvin
