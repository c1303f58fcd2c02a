#pragma once
// Study specification files: a study is a recipe over cases. A study file is
// TOML in the same spirit as case files:
//
//   [study]            name, title, description, case (base case file, relative to this file),
//                      set (overrides for every case, as `kelvin run --set`)
//   [[axes]]           name = "M" | "dt" | "N" | "cells", values = [...] (>= 3 levels, strictly
//                      monotone, no duplicates); for N: grid = "ppc" (fixed particles per cell,
//                      with ppc) or "fixed" (fixed grid); with grid = "ppc" optionally
//                      alpha_exponent = e (the path of the smoothing length: alpha = alpha_0
//                      (dx / dx_0)^e, alpha_0 the base case's alpha at its grid dx_0; e = 1 keeps
//                      alpha / dx, e = 0 keeps alpha in length units, 0 < e < 1 the joint path of
//                      HPM's convergence analyses). M refines the loop inside one simulation
//                      (ring 0 sub-sampled), cells the tracer patch's label cells per side (one
//                      patch sub-sampled); dt and N each make one case per value.
//   [[variants]]       name, set (overrides), expect = "pass" | "fail" | "any" (gate verdict)
//   [[fits]]           quantity, axis, order (a number, or "integrator": the order expected of
//                      the case's integrator for that quantity, expected_order() below, with
//                      its reason), reason (why that order, for a number), tolerance,
//                      window_tolerance, floor, limit = "zero" | "none" (the error must vanish
//                      as h -> 0: the limit test of convergence.hpp; default "zero" for
//                      circulation on M, "none" otherwise), defect_k (k of that test, 3)
//   [gate]             quantity, axis, revolutions, low, high: the two-sided order gate; with
//                      a zero limit also the defect test (check "defect"); optional
//                      dt_consistency = true (needs a dt axis: the e_inf of every dt must agree,
//                      check "dt-consistency"); optional [gate.energy] with max (bound on the
//                      largest |H - H(0)| / available energy at the gate time, every step) and/or
//                      factor + reference (at most factor x that of variant `reference`), check
//                      "energy". A variant passes only if every check passes; each verdict names
//                      the checks that failed.
//   [smoke]            set (extra overrides) and replacement axis values, e.g. M = [...],
//                      for the smoke size that runs in the test suite
//   [work_precision]   timing_revolutions: with both an M and an N axis, one extra "timing"
//                      case per variant, N and M: N particles and a ring of exactly M tracers
//                      (its own ring, not sub-sampled), run for timing_revolutions; the merge
//                      then writes the work-precision table (studies/work_precision.hpp)
//   [points_needed]    targets = [1e-8, ...], quantities = [...] (default: every fit on M): with
//                      an M axis, the points-needed table (studies/points_needed.hpp)
//
// Cases are the variants times the product of the inter-case axes (dt, N). Every key is
// validated; errors name the file, the key and what is allowed.
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "solver/core/config.hpp"

namespace kelvin::study {

class StudyError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct AxisSpec {
  std::string name;             // "M", "dt", "N", "cells"
  std::vector<double> values;   // as given (monotone)
  std::string grid_rule;        // N only: "ppc" or "fixed"
  int ppc = 16;                 // N with grid = "ppc": particles per grid cell (a square)
  double alpha_exponent = NAN;  // N with grid = "ppc": alpha ~ dx^e (NaN: hpm.alpha in dx kept)
  bool intra_case() const { return name == "M" || name == "cells"; }
};

struct VariantSpec {
  std::string name;
  std::vector<std::string> set;
  std::string expect = "pass";  // gate expectation: "pass", "fail", "any"
};

struct FitSpec {
  std::string quantity;
  std::string axis;
  double order = NAN;  // expected order; NaN with order_from_integrator
  bool order_from_integrator = false;
  double tolerance = 0.2;         // expected +- tolerance is "as expected"
  double window_tolerance = 0.2;  // asymptotic window (convergence.hpp)
  double floor = 1e-13;           // round-off floor of |error|
  std::string reason;             // why `order` (printed beside it)
  bool zero_limit = false;        // limit = "zero"
  double defect_k = 3;            // k of the limit test (convergence.hpp)
  bool exponential = false;       // model = "exponential" (convergence.hpp: no order, a rate or `at round-off`)
};

// The expected order of `quantity` on `axis` for an integrator (name, classical order, whether
// symplectic), with the reason. Energy in dt: a symplectic method of order p keeps a modified
// Hamiltonian H + O(dt^p) (backward error analysis, Hairer-Lubich-Wanner IX.8), so max |dH| is
// O(dt^p) and bounded; RK4 on this near-linear oscillatory flow has the stability function
// R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24 with |R(iy)|^2 = 1 - y^6/72 + O(y^8): a relative energy
// loss of y^6/72 per step, (T/dt) (omega dt)^6 / 72 over T, i.e. O(T dt^5): order 5, not 4; any
// other non-symplectic method of order p: O(T dt^p). Anything else: the classical order.
struct ExpectedOrder {
  double order = NAN;
  std::string reason;
};
ExpectedOrder expected_order(const std::string& quantity, const std::string& axis, const std::string& integrator,
                             int classical_order, bool symplectic);

struct GateSpec {
  bool enabled = false;
  std::string quantity = "circulation", axis = "M";
  double revolutions = 3;
  double low = 1.8, high = 2.2;
  bool dt_consistency = false;
  // [gate.energy]: bound on the largest relative energy error at the gate time (NaN: none), and
  // at most energy_factor x that of the variant energy_reference (factor NaN: none).
  double energy_max = NAN;
  double energy_factor = NAN;
  std::string energy_reference;
  bool energy_enabled() const { return std::isfinite(energy_max) || std::isfinite(energy_factor); }
};

// An Eulerian reference solution (reference/) to compare the particle runs with: each case then
// takes a snapshot at `revolutions` on its own PV grid, and the errors of the gridded depth and
// PV against the reference are fitted like any other quantity.
struct ReferenceSpec {
  bool enabled = false;
  std::filesystem::path dir;  // a folder written by `kelvin reference`
  double revolutions = 3;
};

// The work-precision table: the errors come from the study's cases (ring 0 sub-sampled
// to every M: the tracers are passive, so the sub-sampled error is the error of a ring of M
// tracers), the cost from a timing case per (variant, N, M) that carries exactly M tracers.
struct WorkPrecisionSpec {
  bool enabled = false;
  double timing_revolutions = 1;  // length of each timing run [revolutions]
};

// The points-needed table (studies/points_needed.hpp): per variant, quantity on the M axis and
// output time, the fewest points M at which |e_M| <= target holds at that M and every finer one.
struct PointsNeededSpec {
  bool enabled = false;
  std::vector<double> targets;          // |e| bounds, each in (0, 1)
  std::vector<std::string> quantities;  // fitted quantities on M; default: every one
};

struct StudySpec {
  std::filesystem::path file;
  std::string size = "report";  // "report" or "smoke"
  std::string name, title, description;
  std::filesystem::path case_file;
  std::vector<std::string> set;
  std::vector<AxisSpec> axes;
  std::vector<VariantSpec> variants;  // at least one (a nameless default)
  std::vector<FitSpec> fits;
  GateSpec gate;
  ReferenceSpec reference;
  WorkPrecisionSpec work_precision;
  PointsNeededSpec points_needed;

  const AxisSpec* axis(const std::string& name) const;
};

// The quantities a study can fit, with the axes each makes sense on.
struct QuantityInfo {
  std::string name;
  std::vector<std::string> axes;
  std::string meaning;
};
const std::vector<QuantityInfo>& known_quantities();

// Parse and validate. `size` is "report" or "smoke" (applies the [smoke] table).
StudySpec load_study(const std::filesystem::path& file, const std::string& size = "report");
StudySpec parse_study(std::string_view text, const std::filesystem::path& file, const std::string& size = "report");

struct CaseSpec {
  std::size_t index = 0;
  std::string variant;
  std::vector<std::pair<std::string, double>> axis_values;  // inter-case axes only
  std::vector<std::string> overrides;                       // all --set lines applied
  RunConfig config;
  std::string hash;   // config_hash(config)
  std::string label;  // "strang dt=0.01"
  std::string role;   // "" a case of the study's fits; "timing" a work-precision timing case
};

// Every case of the study, in a fixed order (variants outer, axes in file order), then, with
// [work_precision], the timing cases (variants outer, then the inter-case axes, M fastest). Each case's
// configuration is loaded and validated here, so a bad override fails before anything runs.
std::vector<CaseSpec> expand_cases(const StudySpec& spec);

}  // namespace kelvin::study
