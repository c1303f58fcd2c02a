// Parsing and validation of study files; expansion into cases. See study_spec.hpp.
#include "studies/study_spec.hpp"

#include "io/text.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include <toml++/toml.h>

#include "io/atomic_file.hpp"
#include "io/config_io.hpp"
#include "studies/convergence.hpp"

namespace kelvin::study {

namespace {

std::string fmt(double v) { return text::number("%.12g", v); }

// Reads one table, remembering which keys were used, so that unknown ones can be reported
// with the closest valid key.
class TableReader {
 public:
  TableReader(const toml::table& t, std::string where, std::string file)
      : t_(t), where_(std::move(where)), file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw StudyError(file_ + ": " + dotted(key) + " " + what);
  }
  std::string dotted(const std::string& key) const { return where_.empty() ? key : where_ + "." + key; }

  const toml::node* get(const std::string& key) {
    used_.insert(key);
    return t_.get(key);
  }
  std::string str(const std::string& key, const std::string& def, bool required = false) {
    const toml::node* n = get(key);
    if (!n) {
      if (required) fail(key, "is required (a string)");
      return def;
    }
    if (!n->is_string()) fail(key, "must be a string");
    return std::string(n->as_string()->get());
  }
  double number(const std::string& key, double def) {
    const toml::node* n = get(key);
    if (!n) return def;
    return as_number(*n, key);
  }
  double as_number(const toml::node& n, const std::string& key) const {
    double v = NAN;
    if (n.is_integer())
      v = static_cast<double>(n.as_integer()->get());
    else if (n.is_floating_point())
      v = n.as_floating_point()->get();
    else if (n.is_string()) {
      try {
        v = parse_pi_expression(n.as_string()->get());
      } catch (const std::exception& e) { fail(key, std::string("is not a number: ") + e.what()); }
    } else
      fail(key, "must be a number");
    if (!std::isfinite(v)) fail(key, "must be finite");
    return v;
  }
  std::vector<std::string> strings(const std::string& key) {
    std::vector<std::string> out;
    const toml::node* n = get(key);
    if (!n) return out;
    const toml::array* a = n->as_array();
    if (!a) fail(key, "must be an array of strings such as [\"time.dt=0.005\"]");
    for (const auto& e : *a) {
      if (!e.is_string()) fail(key, "must be an array of strings such as [\"time.dt=0.005\"]");
      out.emplace_back(e.as_string()->get());
    }
    return out;
  }
  std::vector<double> numbers(const std::string& key) {
    std::vector<double> out;
    const toml::node* n = get(key);
    if (!n) return out;
    const toml::array* a = n->as_array();
    if (!a) fail(key, "must be an array of numbers");
    for (const auto& e : *a) out.push_back(as_number(e, key));
    return out;
  }
  void check_unknown(const std::vector<std::string>& allowed) const {
    for (const auto& [k, v] : t_) {
      const std::string key(k.str());
      if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
      const std::string s = closest_name(key, allowed);
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw StudyError(file_ + ": unknown key " + dotted(key) +
                       (s.empty() ? "" : " (did you mean '" + dotted(s) + "'?)") + "; allowed: " + list);
    }
  }

 private:
  const toml::table& t_;
  std::string where_, file_;
  std::set<std::string> used_;
};

const toml::table* sub_table(const toml::table& root, const std::string& key, const std::string& file, bool required) {
  const toml::node* n = root.get(key);
  if (!n) {
    if (required) throw StudyError(file + ": the [" + key + "] table is required");
    return nullptr;
  }
  if (!n->is_table()) throw StudyError(file + ": " + key + " must be a table [" + key + "]");
  return n->as_table();
}

const toml::array* table_array(const toml::table& root, const std::string& key, const std::string& file) {
  const toml::node* n = root.get(key);
  if (!n) return nullptr;
  const toml::array* a = n->as_array();
  if (!a || !a->is_array_of_tables())
    throw StudyError(file + ": " + key + " must be an array of tables [[" + key + "]]");
  return a;
}

// Ranges of the integer axes, those of the keys they set (io/config_io.cpp): particles.n in
// [2, 8192], rings.M in [3, 10000000]; with grid = "ppc", hpm.grid = N/sqrt(ppc) >= 4 bounds ppc.
constexpr double min_N = 2, max_N = 8192, min_M = 3, max_M = 10000000;
constexpr double max_cells = 1024;                     // patch.cells in [0, 1024]
constexpr double max_ppc = (max_N / 4) * (max_N / 4);  // 4194304

void validate_axis(const AxisSpec& ax, const std::string& where, const std::string& file) {
  const std::string at = file + ": " + where;
  if (ax.values.size() < 3)
    throw StudyError(at + ".values has " + std::to_string(ax.values.size()) +
                     " refinement levels; a convergence order needs at least 3");
  for (double v : ax.values)
    if (!(v > 0)) throw StudyError(at + ".values: " + fmt(v) + " is not > 0");
  std::vector<double> sorted = ax.values;
  std::sort(sorted.begin(), sorted.end());
  if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end())
    throw StudyError(at + ".values has a duplicate value; every refinement level must be distinct");
  const bool inc = std::is_sorted(ax.values.begin(), ax.values.end());
  const bool dec = std::is_sorted(ax.values.rbegin(), ax.values.rend());
  if (!inc && !dec) throw StudyError(at + ".values is not monotone; list the levels coarse to fine or fine to coarse");
  if (ax.name == "M" || ax.name == "N") {
    // The levels become rings[0].M / particles.n overrides (integers): keep them in those keys' ranges.
    const double lo = ax.name == "M" ? min_M : min_N, hi = ax.name == "M" ? max_M : max_N;
    const char* key = ax.name == "M" ? "rings.M" : "particles.n";
    for (double v : ax.values) {
      if (v != std::floor(v)) throw StudyError(at + ".values: " + fmt(v) + " is not a whole number");
      if ((ax.name == "N" && v < lo) || v > hi)  // M < 3 gets its own message below
        throw StudyError(at + ".values: " + ax.name + " = " + fmt(v) + " is out of range: must be in [" + fmt(lo) +
                         ", " + fmt(hi) + "] (the range of " + key + ")");
    }
  }
  if (ax.name == "cells") {
    // One tracer patch of the finest resolution, sub-sampled (patch.cells, patch.sample_cells).
    const double top = sorted.back();
    for (double v : ax.values) {
      if (v != std::floor(v) || v < 1 || v > max_cells)
        throw StudyError(at + ".values: cells = " + fmt(v) + " is out of range: must be a whole number in [1, " +
                         fmt(max_cells) + "] (the range of patch.cells)");
      if (std::fmod(top, v) != 0)
        throw StudyError(at + ".values: cells = " + fmt(v) + " does not divide the finest cells = " + fmt(top) +
                         " (all resolutions come from one patch, sub-sampled)");
    }
  }
  if (ax.name == "M") {
    const double top = sorted.back();
    for (double v : ax.values) {
      if (v < 3) throw StudyError(at + ".values: a loop needs M >= 3, got " + fmt(v));
      if (std::fmod(top, v) != 0)
        throw StudyError(at + ".values: M = " + fmt(v) + " does not divide the finest M = " + fmt(top) +
                         " (all resolutions come from one ring, sub-sampled)");
    }
  }
  if (ax.name == "N" && ax.grid_rule == "ppc") {
    const int side = static_cast<int>(std::lround(std::sqrt(static_cast<double>(ax.ppc))));
    if (side * side != ax.ppc)
      throw StudyError(at + ".ppc = " + std::to_string(ax.ppc) + " must be a square (4, 16, 64, ...)");
    for (double v : ax.values)
      if (static_cast<long>(v) % side != 0)
        throw StudyError(at + ".values: N = " + fmt(v) + " is not a multiple of sqrt(ppc) = " + std::to_string(side));
  }
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

}  // namespace

const std::vector<QuantityInfo>& known_quantities() {
  static const std::vector<QuantityInfo> q = {
      {"circulation",
       {"M", "dt", "N"},
       "|e_M| = |C_M(t) - C_M(0)| / |C_M(0)| of ring 0 (finest M on the dt and N axes), central loop sum"},
      {"circulation_forward",
       {"M", "dt", "N"},
       "the same with the forward loop sum (paper eq. 4.5; docs/method.md section 5.1)"},
      {"circulation_fourth", {"M", "dt", "N"}, "the same with the fourth-order central difference of X in s"},
      {"circulation_spectral", {"M", "dt", "N"}, "the same with the spectral (FFT) derivative of the closed loop"},
      {"energy", {"dt", "N"}, "max over [0, t] of |H - H(0)| / available energy"},
      {"ubar_pv_drift",
       {"dt", "N"},
       "PV of the mass-weighted velocity u-bar (eq. 3.4, a noise and resolution diagnostic, not the conserved field): RMS over particles of q_k(t) - q_k(0), relative to the PV anomaly scale"},
      {"ubar_pv_drift_max",
       {"dt", "N"},
       "u-bar PV: max over particles of |q_k(t) - q_k(0)|, relative to the PV anomaly scale"},
      {"ubar_enstrophy_q2",
       {"dt", "N"},
       "u-bar PV: (Q(t) - Q(0)) / Q(0) for f(q) = q^2, particle weights, interpolated q_k(t)"},
      {"ubar_enstrophy_q3", {"dt", "N"}, "the same for f(q) = q^3"},
      {"ubar_enstrophy_anomaly", {"dt", "N"}, "the same for f(q) = (q - f0/H)^2"},
      {"ubar_enstrophy_q2_grid", {"dt", "N"}, "u-bar PV: (Q(t) - Q(0)) / Q(0), f(q) = q^2, from the gridded field"},
      {"ubar_enstrophy_q3_grid", {"dt", "N"}, "the same for f(q) = q^3"},
      {"ubar_enstrophy_anomaly_grid", {"dt", "N"}, "the same for f(q) = (q - f0/H)^2"},
      {"stokes_particles", {"dt", "N"}, "(sum of m_k q_k inside ring 0 - C) / C at its finest M"},
      {"stokes_grid", {"dt", "N"}, "(grid integral of zeta inside ring 0 + f0 A - C) / C at its finest M"},
      {"patch_pv_drift",
       {"cells"},
       "RMS over label cells of q_ij(t) - q_ij(0), the conserved field's PV (tracer patch), relative to its anomaly scale"},
      {"patch_pv_drift_max", {"cells"}, "max over label cells of |q_ij(t) - q_ij(0)|, relative to the anomaly scale"},
      {"patch_enstrophy_anomaly",
       {"cells"},
       "(Q(t) - Q(0)) / Q(0) of the conserved field, f(q) = (q - f0/H)^2, cell masses"},
      {"patch_depth_diff",
       {"cells"},
       "RMS over label cells of h_o/|X_a| - hbar (the two depths), relative to max |h_o - H|"},
      {"depth_l2", {"dt", "N"}, "RMS of gridded depth - reference depth over the shared nodes, / max |h_ref - H|"},
      {"depth_max", {"dt", "N"}, "max |gridded depth - reference depth| over the shared nodes, / max |h_ref - H|"},
      {"pv_l2", {"dt", "N"}, "RMS of gridded PV - reference PV over the shared nodes, / max |q_ref - f0/H|"},
      {"pv_max", {"dt", "N"}, "max |gridded PV - reference PV| over the shared nodes, / max |q_ref - f0/H|"},
  };
  return q;
}

ExpectedOrder expected_order(const std::string& quantity, const std::string& axis, const std::string& integrator,
                             int classical_order, bool symplectic) {
  const double p = classical_order;
  const std::string ps = std::to_string(classical_order);
  if (quantity == "energy" && axis == "dt") {
    if (integrator == "rk4")
      return {5, "rk4: |R(iy)|^2 = 1 - y^6/72 + O(y^8), an energy loss O(dt^6) per step, O(T dt^5) over T"};
    if (symplectic)
      return {p, integrator + ": symplectic of order " + ps + ", modified Hamiltonian H + O(dt^" + ps +
                     "), bounded energy error O(dt^" + ps + ")"};
    return {p, integrator + ": not symplectic, order " + ps + ": energy error O(T dt^" + ps + ")"};
  }
  return {p, integrator + ": classical order " + ps};
}

const AxisSpec* StudySpec::axis(const std::string& n) const {
  for (const auto& a : axes)
    if (a.name == n) return &a;
  return nullptr;
}

StudySpec load_study(const std::filesystem::path& file, const std::string& size) {
  std::error_code ec;
  if (!std::filesystem::exists(std::filesystem::status(file, ec)))
    throw StudyError(file.string() + ": no such study file");
  std::string text;
  try {
    text = read_regular_file(file, "study file", std::uintmax_t(1) << 20);  // a study file is a page of text
  } catch (const std::runtime_error& e) { throw StudyError(e.what()); }
  if (text.find_first_not_of(" \t\r\n") == std::string::npos)
    throw StudyError(file.string() + ": the study file is empty (only blanks); expected a TOML study file");
  return parse_study(text, file, size);
}

StudySpec parse_study(std::string_view text, const std::filesystem::path& file, const std::string& size) {
  const std::string fname = file.string();
  if (size != "report" && size != "smoke")
    throw StudyError("--size must be \"report\" or \"smoke\", got \"" + size + "\"");
  toml::table root;
  try {
    root = toml::parse(text, fname);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << fname << ":" << e.source().begin.line << ":" << e.source().begin.column
       << ": TOML syntax error: " << e.description();
    throw StudyError(os.str());
  }
  StudySpec s;
  s.file = file;
  s.size = size;
  TableReader top(root, "", fname);
  top.check_unknown({"study", "axes", "variants", "fits", "gate", "smoke", "reference", "work_precision", "points_needed"});

  {
    TableReader r(*sub_table(root, "study", fname, true), "study", fname);
    s.name = r.str("name", "", true);
    s.title = r.str("title", s.name);
    s.description = r.str("description", "");
    const std::string c = r.str("case", "", true);
    s.case_file = file.parent_path() / c;
    s.set = r.strings("set");
    r.check_unknown({"name", "title", "description", "case", "set"});
    if (s.name.empty() || s.name.find_first_of("/\\ .") != std::string::npos)
      r.fail("name", "must be a non-empty word without '/', '\\\\', '.' or spaces (it names the output folder)");
  }

  if (const toml::array* axes = table_array(root, "axes", fname)) {
    std::size_t i = 0;
    for (const auto& node : *axes) {
      const std::string where = "axes[" + std::to_string(i++) + "]";
      TableReader r(*node.as_table(), where, fname);
      AxisSpec ax;
      ax.name = r.str("name", "", true);
      if (ax.name != "M" && ax.name != "dt" && ax.name != "N" && ax.name != "cells")
        r.fail("name", "= \"" + ax.name + "\" is not a refinement axis; known: M, dt, N, cells");
      if (s.axis(ax.name)) r.fail("name", "= \"" + ax.name + "\" appears twice");
      ax.values = r.numbers("values");
      if (ax.name == "N") {
        ax.grid_rule = r.str("grid", "ppc");
        if (ax.grid_rule != "ppc" && ax.grid_rule != "fixed") r.fail("grid", "must be \"ppc\" or \"fixed\"");
        const double ppc = r.number("ppc", 16);
        if (!(ppc == std::floor(ppc) && ppc >= 1 && ppc <= max_ppc))
          r.fail("ppc", "= " + fmt(ppc) + " is out of range: must be a whole number in [1, " + fmt(max_ppc) +
                            "] (particles per grid cell, a square: 1, 4, 16, 64, ...)");
        ax.ppc = static_cast<int>(ppc);
        ax.alpha_exponent = r.number("alpha_exponent", NAN);
        if (!std::isnan(ax.alpha_exponent)) {
          if (!(ax.alpha_exponent >= 0 && ax.alpha_exponent <= 1))
            r.fail("alpha_exponent",
                   "= " + fmt(ax.alpha_exponent) +
                       " is out of range: must be in [0, 1] (alpha ~ dx^e: 0 fixed length, 1 fixed alpha / dx)");
          if (ax.grid_rule != "ppc") r.fail("alpha_exponent", "needs grid = \"ppc\" (the grid must change with N)");
        }
        r.check_unknown({"name", "values", "grid", "ppc", "alpha_exponent"});
      } else {
        r.check_unknown({"name", "values"});
      }
      validate_axis(ax, where, fname);
      s.axes.push_back(ax);
    }
  }

  if (const toml::array* vs = table_array(root, "variants", fname)) {
    std::size_t i = 0;
    std::set<std::string> names;
    for (const auto& node : *vs) {
      const std::string where = "variants[" + std::to_string(i++) + "]";
      TableReader r(*node.as_table(), where, fname);
      VariantSpec v;
      v.name = r.str("name", "", true);
      if (!names.insert(v.name).second) r.fail("name", "= \"" + v.name + "\" appears twice");
      // The name labels files and a folder under OUT/snapshots/: it must stay a plain name there.
      if (v.name.find_first_of("/\\") != std::string::npos || (!v.name.empty() && v.name[0] == '.') ||
          std::any_of(v.name.begin(), v.name.end(), [](char ch) { return static_cast<unsigned char>(ch) < 0x20; }))
        r.fail("name", "= \"" + v.name +
                           "\" must not contain '/', '\\' or control characters nor start with '.' "
                           "(it names a folder inside the output folder)");
      v.set = r.strings("set");
      v.expect = r.str("expect", "pass");
      if (v.expect != "pass" && v.expect != "fail" && v.expect != "any")
        r.fail("expect", "must be \"pass\", \"fail\" or \"any\"");
      r.check_unknown({"name", "set", "expect"});
      s.variants.push_back(v);
    }
  }
  if (s.variants.empty()) s.variants.push_back(VariantSpec{});

  if (const toml::array* fs = table_array(root, "fits", fname)) {
    std::size_t i = 0;
    for (const auto& node : *fs) {
      const std::string where = "fits[" + std::to_string(i++) + "]";
      TableReader r(*node.as_table(), where, fname);
      FitSpec f;
      f.quantity = r.str("quantity", "", true);
      f.axis = r.str("axis", "", true);
      const auto& qs = known_quantities();
      auto q = std::find_if(qs.begin(), qs.end(), [&](const QuantityInfo& x) { return x.name == f.quantity; });
      if (q == qs.end()) {
        std::vector<std::string> names;
        for (const auto& x : qs) names.push_back(x.name);
        const std::string sug = closest_name(f.quantity, names);
        r.fail("quantity", "= \"" + f.quantity + "\" is not a known quantity" +
                               (sug.empty() ? "" : " (did you mean '" + sug + "'?)") + "; known: " + join(names));
      }
      if (std::find(q->axes.begin(), q->axes.end(), f.axis) == q->axes.end())
        r.fail("axis", "= \"" + f.axis + "\" does not apply to " + f.quantity + "; allowed: " + join(q->axes));
      if (!s.axis(f.axis)) r.fail("axis", "= \"" + f.axis + "\" is not one of this study's [[axes]]");
      if (const toml::node* o = r.get("order")) {
        if (o->is_string() && o->as_string()->get() == "integrator")
          f.order_from_integrator = true;
        else
          f.order = r.as_number(*o, "order");
      }
      f.tolerance = r.number("tolerance", f.tolerance);
      f.window_tolerance = r.number("window_tolerance", f.window_tolerance);
      f.floor = r.number("floor", f.floor);
      f.reason = r.str("reason", "");
      if (f.order_from_integrator && !f.reason.empty())
        r.fail("reason", "is given by the integrator with order = \"integrator\"; state a reason only for a number");
      const bool circ = f.quantity.rfind("circulation", 0) == 0;
      const std::string limit = r.str("limit", circ && f.axis == "M" ? "zero" : "none");
      if (limit != "zero" && limit != "none") r.fail("limit", "must be \"zero\" or \"none\", got \"" + limit + "\"");
      f.zero_limit = limit == "zero";
      if (f.zero_limit && (!circ || f.axis != "M"))
        r.fail(
            "limit",
            "= \"zero\" needs a signed error that vanishes as h -> 0; of the known quantities only "
            "circulation on axis M is one, in any loop quadrature (the others are magnitudes or converge to a floor)");
      const std::string model = r.str("model", "power");
      if (model != "power" && model != "exponential")
        r.fail("model", "must be \"power\" or \"exponential\", got \"" + model + "\"");
      f.exponential = model == "exponential";
      if (f.exponential && (std::isfinite(f.order) || f.order_from_integrator))
        r.fail("order",
               "has no meaning with model = \"exponential\" (an exponential fit reports a rate, not an order)");
      f.defect_k = r.number("defect_k", f.defect_k);
      if (!(f.defect_k > 0)) r.fail("defect_k", "must be > 0 (the limit test flags |e_inf| > defect_k u + b)");
      if (!(f.tolerance > 0)) r.fail("tolerance", "must be > 0");
      if (!(f.window_tolerance > 0)) r.fail("window_tolerance", "must be > 0");
      if (!(f.floor >= 0)) r.fail("floor", "must be >= 0");
      r.check_unknown({"quantity", "axis", "order", "reason", "tolerance", "window_tolerance", "floor", "limit",
                       "defect_k", "model"});
      s.fits.push_back(f);
    }
  }

  if (const toml::table* g = sub_table(root, "gate", fname, false)) {
    TableReader r(*g, "gate", fname);
    s.gate.enabled = true;
    s.gate.quantity = r.str("quantity", s.gate.quantity);
    s.gate.axis = r.str("axis", s.gate.axis);
    s.gate.revolutions = r.number("revolutions", s.gate.revolutions);
    s.gate.low = r.number("low", s.gate.low);
    s.gate.high = r.number("high", s.gate.high);
    if (const toml::node* d = r.get("dt_consistency")) {
      if (!d->is_boolean()) r.fail("dt_consistency", "must be true or false");
      s.gate.dt_consistency = d->as_boolean()->get();
      if (s.gate.dt_consistency && !s.axis("dt"))
        r.fail("dt_consistency", "= true needs a dt axis ([[axes]] name = \"dt\"): it compares e_inf across dt");
    }
    if (r.get("energy")) {
      const toml::table* e = sub_table(*g, "energy", fname, true);
      TableReader er(*e, "gate.energy", fname);
      s.gate.energy_max = er.number("max", NAN);
      s.gate.energy_factor = er.number("factor", NAN);
      s.gate.energy_reference = er.str("reference", "");
      er.check_unknown({"max", "factor", "reference"});
      if (r.get("energy") && !s.gate.energy_enabled())
        er.fail("max", "or gate.energy.factor is required (a bound, or a factor over a reference variant)");
      if (!std::isnan(s.gate.energy_max) && !(s.gate.energy_max > 0)) er.fail("max", "must be > 0");
      if (!std::isnan(s.gate.energy_factor)) {
        if (!(s.gate.energy_factor >= 1))
          er.fail("factor", "must be >= 1 (a variant at most factor x the reference's error)");
        const bool known = std::any_of(s.variants.begin(), s.variants.end(),
                                       [&](const VariantSpec& v) { return v.name == s.gate.energy_reference; });
        if (!known) er.fail("reference", "= \"" + s.gate.energy_reference + "\" must name one of the [[variants]]");
      } else if (!s.gate.energy_reference.empty()) {
        er.fail("reference", "needs gate.energy.factor");
      }
    }
    r.check_unknown({"quantity", "axis", "revolutions", "low", "high", "dt_consistency", "energy"});
    if (!(s.gate.low < s.gate.high)) r.fail("low", "must be below gate.high");
    bool fitted = false;
    for (const auto& f : s.fits) fitted = fitted || (f.quantity == s.gate.quantity && f.axis == s.gate.axis);
    if (!fitted)
      r.fail("quantity", "= \"" + s.gate.quantity + "\" on axis " + s.gate.axis + " is not among the [[fits]]");
  }

  if (const toml::table* rt = sub_table(root, "reference", fname, false)) {
    TableReader r(*rt, "reference", fname);
    s.reference.enabled = true;
    s.reference.dir = file.parent_path() / r.str("dir", "", true);
    s.reference.revolutions = r.number("revolutions", s.reference.revolutions);
    r.check_unknown({"dir", "revolutions"});
    std::error_code ec;
    if (!std::filesystem::is_regular_file(s.reference.dir / "index.json", ec))
      r.fail("dir", "= " + s.reference.dir.string() +
                        " holds no reference solution (index.json); regenerate it "
                        "with `kelvin reference` (see reference/README.md)");
  }

  if (const toml::table* wp = sub_table(root, "work_precision", fname, false)) {
    TableReader r(*wp, "work_precision", fname);
    s.work_precision.enabled = true;
    s.work_precision.timing_revolutions = r.number("timing_revolutions", s.work_precision.timing_revolutions);
    r.check_unknown({"timing_revolutions"});
    if (!(s.work_precision.timing_revolutions > 0)) r.fail("timing_revolutions", "must be > 0 (revolutions)");
  }

  if (const toml::table* pn = sub_table(root, "points_needed", fname, false)) {
    TableReader r(*pn, "points_needed", fname);
    s.points_needed.enabled = true;
    s.points_needed.targets = r.numbers("targets");
    if (r.get("quantities")) s.points_needed.quantities = r.strings("quantities");
    r.check_unknown({"targets", "quantities"});
    if (s.points_needed.targets.empty()) r.fail("targets", "must list at least one error bound");
    for (double t : s.points_needed.targets)
      if (!(t > 0 && t < 1)) r.fail("targets", "= " + fmt(t) + " is out of range: each must lie in (0, 1)");
    for (const auto& q : s.points_needed.quantities)
      if (std::none_of(s.fits.begin(), s.fits.end(), [&](const FitSpec& f) { return f.quantity == q && f.axis == "M"; }))
        r.fail("quantities", "= \"" + q + "\" is not fitted on the M axis by any [[fits]] table");
  }

  if (const toml::table* sm = sub_table(root, "smoke", fname, false)) {
    TableReader r(*sm, "smoke", fname);
    std::vector<std::string> allowed = {"set"};
    for (auto& ax : s.axes) allowed.push_back(ax.name);
    r.check_unknown(allowed);
    if (size == "smoke") {
      for (const auto& x : r.strings("set")) s.set.push_back(x);
      for (auto& ax : s.axes)
        if (r.get(ax.name)) {
          ax.values = r.numbers(ax.name);
          validate_axis(ax, "smoke." + ax.name, fname);
        }
    }
  } else if (size == "smoke") {
    // Running the report size under the name of a smoke test would be a silent lie about its cost.
    throw StudyError(fname +
                     ": --size smoke: this study has no [smoke] table (the smaller axes and settings of "
                     "its smoke size); run it without --size smoke, or add a [smoke] table");
  }

  if (s.axes.empty()) throw StudyError(fname + ": a study needs at least one [[axes]] table (M, dt or N)");
  if (s.fits.empty()) throw StudyError(fname + ": a study needs at least one [[fits]] table");
  if (s.points_needed.enabled && !s.axis("M"))
    throw StudyError(fname + ": [points_needed] needs an M axis (the points of the loop)");
  if (s.work_precision.enabled && (!s.axis("M") || !s.axis("N")))
    throw StudyError(fname + ": [work_precision] needs both an M and an N axis (error against M, cost against N)");
  return s;
}

std::vector<CaseSpec> expand_cases(const StudySpec& spec) {
  // Inter-case axes: their cartesian product, in file order, last axis fastest.
  std::vector<const AxisSpec*> inter;
  for (const auto& a : spec.axes)
    if (!a.intra_case()) inter.push_back(&a);
  std::vector<std::vector<std::pair<std::string, double>>> combos = {{}};
  for (const AxisSpec* a : inter) {
    std::vector<std::vector<std::pair<std::string, double>>> next;
    for (const auto& c : combos)
      for (double v : a->values) {
        auto d = c;
        d.emplace_back(a->name, v);
        next.push_back(d);
      }
    combos = next;
  }
  std::vector<double> m_levels, cell_levels;
  if (const AxisSpec* m = spec.axis("M")) {
    m_levels = m->values;
    std::sort(m_levels.begin(), m_levels.end());
  }
  if (const AxisSpec* a = spec.axis("cells")) {
    cell_levels = a->values;
    std::sort(cell_levels.begin(), cell_levels.end());
  }
  // One case: the variant, the inter-case axis values, and the ring: every M level sub-sampled
  // from one ring of the finest M (a study case), or a ring of exactly `timing_M` tracers
  // (a work-precision timing case, run for timing_revolutions).
  std::vector<CaseSpec> cases;
  auto add_case = [&](const VariantSpec& var, const std::vector<std::pair<std::string, double>>& combo, long timing_M) {
    const bool timing = timing_M > 0;
    CaseSpec c;
    c.index = cases.size();
    c.variant = var.name;
    c.axis_values = combo;
    c.role = timing ? "timing" : "";
    c.overrides = spec.set;
    for (const auto& x : var.set) c.overrides.push_back(x);
    if (timing) {
      c.overrides.push_back("rings[0].M=" + std::to_string(timing_M));
      c.overrides.push_back("rings[0].sample_M=[" + std::to_string(timing_M) + "]");
      c.overrides.push_back("output.revolutions=[" + fmt(spec.work_precision.timing_revolutions) + "]");
      c.axis_values.emplace_back("M", static_cast<double>(timing_M));
    } else if (!m_levels.empty()) {
      std::string list;
      for (double x : m_levels) list += (list.empty() ? "" : ",") + std::to_string(static_cast<long>(x));
      c.overrides.push_back("rings[0].M=" + std::to_string(static_cast<long>(m_levels.back())));
      c.overrides.push_back("rings[0].sample_M=[" + list + "]");
    }
    if (!cell_levels.empty()) {
      std::string list;
      for (double x : cell_levels) list += (list.empty() ? "" : ",") + std::to_string(static_cast<long>(x));
      c.overrides.push_back("patch.cells=" + std::to_string(static_cast<long>(cell_levels.back())));
      c.overrides.push_back("patch.sample_cells=[" + list + "]");
    }
    std::string label = var.name;
    for (const auto& [name, value] : combo) {
      if (name == "dt") c.overrides.push_back("time.dt=" + fmt(value));
      if (name == "N") {
        const auto n = static_cast<long>(value);
        c.overrides.push_back("particles.n=" + std::to_string(n));
        const AxisSpec* ax = spec.axis("N");
        if (ax->grid_rule == "ppc") {
          const long side = std::lround(std::sqrt(static_cast<double>(ax->ppc)));
          c.overrides.push_back("hpm.grid=" + std::to_string(n / side));
          if (std::isfinite(ax->alpha_exponent)) {
            // alpha = alpha_0 (dx/dx_0)^e, so alpha/dx = (alpha_0/dx_0) (grid/grid_0)^(1 - e).
            std::vector<std::string> base_set = spec.set;
            base_set.insert(base_set.end(), var.set.begin(), var.set.end());
            RunConfig base;
            try {
              base = load_config(spec.case_file, base_set);
            } catch (const std::exception& e) {
              throw StudyError(spec.file.string() + ": variant " + var.name + ": " + e.what());
            }
            const double ratio = static_cast<double>(n / side) / base.hpm.grid;
            std::ostringstream os;
            os.precision(17);
            os << "hpm.alpha=" << base.hpm.alpha_dx * std::pow(ratio, 1 - ax->alpha_exponent);
            c.overrides.push_back(os.str());
          }
        }
      }
      label += (label.empty() ? "" : " ") + name + "=" + fmt(value);
    }
    if (timing) label += (label.empty() ? "" : " ") + ("M=" + std::to_string(timing_M) + " timing");
    c.label = label.empty() ? spec.name : label;
    try {
      c.config = load_config(spec.case_file, c.overrides);
    } catch (const std::exception& e) {
      throw StudyError(spec.file.string() + ": case " + std::to_string(c.index) + " (" + c.label + "): " + e.what());
    }
    if (spec.axis("M") && c.config.rings.empty())
      throw StudyError(spec.file.string() + ": the M axis needs a ring in the base case " + spec.case_file.string());
    if (spec.reference.enabled && !timing) {
      // A snapshot at the reference time on the run's own PV grid (load once more with it).
      std::ostringstream os;
      os.precision(17);
      os << "output.snapshots=[" << spec.reference.revolutions << "]";
      c.overrides.push_back(os.str());
      c.overrides.push_back("output.snapshot_grid=" + std::to_string(c.config.pv_grid_resolved()));
      try {
        c.config = load_config(spec.case_file, c.overrides);
      } catch (const std::exception& e) {
        throw StudyError(spec.file.string() + ": case " + std::to_string(c.index) + " (" + c.label +
                         "), with the reference snapshot: " + e.what());
      }
    }
    c.hash = config_hash(c.config);
    cases.push_back(std::move(c));
  };
  for (const auto& var : spec.variants)
    for (const auto& combo : combos) add_case(var, combo, 0);
  if (spec.work_precision.enabled)
    for (const auto& var : spec.variants)
      for (const auto& combo : combos)
        for (double m : m_levels) add_case(var, combo, static_cast<long>(m));
  return cases;
}

}  // namespace kelvin::study
