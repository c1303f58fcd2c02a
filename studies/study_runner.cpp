// Case records, resumable case runs, merging into the convergence table, the gate, and the
// study's report files. See study_runner.hpp.
#include "studies/study_runner.hpp"

#include "io/text.hpp"

#include <gsl/gsl_fit.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "io/hash.hpp"
#include "solver/simd/dispatch.hpp"
#include "solver/run/threads.hpp"
#include "io/atomic_file.hpp"
#include "io/config_io.hpp"
#include "io/snapshot_io.hpp"
#include "solver/diagnostics/diagnostics.hpp"
#include "solver/time/integrators.hpp"
#include "reference/reference_data.hpp"
#include "studies/convergence_writers.hpp"
#include "studies/work_precision.hpp"
#include "studies/points_needed.hpp"

namespace kelvin::study {

namespace {

std::string num(const char* f, double v) { return std::isfinite(v) ? text::number(f, v) : std::string(); }

// Output times are stored in time units; tables speak revolutions, rounded so that keys match.
double revolutions(double t, double period) {
  if (!std::isfinite(period) || period <= 0) return NAN;
  return std::round(t / period * 1e9) / 1e9;
}

// Least-squares slope of y on x (GSL); NaN with fewer than two points.
double slope(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.size() < 2) return NAN;
  double c0, c1, cov00, cov01, cov11, sumsq;
  gsl_fit_linear(x.data(), 1, y.data(), 1, x.size(), &c0, &c1, &cov00, &cov01, &cov11, &sumsq);
  return c1;
}

}  // namespace

// One implementation for records and checkpoints (the standard FNV-1a of io/hash.hpp).
const std::string& binary_hash() { return kelvin::executable_hash(); }

std::map<std::string, double> reference_errors(const Snapshot& s, const reference::ReferenceSet& ref) {
  const reference::ReferenceSnapshot& r = ref.at(s.t, 1e-9 * std::max(1.0, s.t));
  const int n = s.n, m = r.m;
  if (std::abs(r.L - s.L) > 1e-12 * s.L || std::abs(r.x0 - s.x0) > 1e-12 * s.L || std::abs(r.y0 - s.y0) > 1e-12 * s.L)
    throw StudyError("the reference solution's domain differs from the run's");
  const int k = std::min(n, m);
  if (std::max(n, m) % k != 0)
    throw StudyError("the run's grid (" + std::to_string(n) + ") and the reference grid (" + std::to_string(m) +
                     ") do not nest: one must divide the other");
  const int sr = n / k, sf = m / k;  // strides into the run's and the reference's grids
  double h_scale = 0, q_scale = 0;
  const double H = ref.index.at("physics").at("H").get<double>();
  const double f0 = ref.index.at("physics").at("f0").get<double>();
  for (std::size_t i = 0; i < r.h.size(); ++i) {
    h_scale = std::max(h_scale, std::abs(r.h[i] - H));
    q_scale = std::max(q_scale, std::abs(r.q[i] - f0 / H));
  }
  double eh2 = 0, ehm = 0, eq2 = 0, eqm = 0;
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j) {
      const std::size_t a = static_cast<std::size_t>(i * sr) * n + static_cast<std::size_t>(j * sr);
      const std::size_t b = static_cast<std::size_t>(i * sf) * m + static_cast<std::size_t>(j * sf);
      const double dh = s.h[a] - r.h[b], dq = s.q[a] - r.q[b];
      eh2 += dh * dh;
      eq2 += dq * dq;
      ehm = std::max(ehm, std::abs(dh));
      eqm = std::max(eqm, std::abs(dq));
    }
  const double nk = static_cast<double>(k) * k;
  return {{"depth_l2", std::sqrt(eh2 / nk) / h_scale},
          {"depth_max", ehm / h_scale},
          {"pv_l2", std::sqrt(eq2 / nk) / q_scale},
          {"pv_max", eqm / q_scale}};
}

double circulation_round_off(std::size_t M, double abs_sum_t, double abs_sum_0, double C0, long steps) {
  constexpr double eps = 0x1p-53;
  const double k = 2.0 * static_cast<double>(M) + 4;
  const double gamma = k * eps / (1 - k * eps);
  return (gamma * (abs_sum_t + abs_sum_0) + 4 * static_cast<double>(steps) * eps * abs_sum_t) / std::abs(C0);
}

namespace {
// |Q(f0 t)^-1 P(t) - P(0)|: the change of the linear momentum in the rotating frame, where an
// exact solution with P(0) != 0 keeps it rotating (momentum_unrotated, diagnostics.hpp).
double momentum_change(const DiagRow& d, const DiagRow& d0, double f0) {
  const auto p = momentum_unrotated(d.px, d.py, f0, d.t - d0.t);
  return std::hypot(p[0] - d0.px, p[1] - d0.py);
}
}  // namespace

CaseRecord make_case_record(const CaseSpec& c, const RunRecord& rec, const Provenance& prov,
                            const reference::ReferenceSet* ref) {
  CaseRecord r;
  r.hash = c.hash;
  r.binary = binary_hash();
  r.variant = c.variant;
  r.label = c.label;
  r.role = c.role;
  r.axis_values = c.axis_values;
  r.config = config_to_json(rec.config);
  r.provenance = kelvin::to_json(prov);
  r.revolution_period = rec.config.physics.revolution_period();
  r.circulation = rec.circulation;
  r.loops = rec.loops;
  for (const auto& ps : rec.patch_pv)
    for (const auto& row : ps.rows) r.patch.push_back(row);
  r.dt = rec.config.dt;
  // Disorder: the momentum growth of every row (study_runner.hpp).
  std::vector<double> momentum_growth(rec.diagnostics.size(), NAN);
  if (!rec.diagnostics.empty()) {
    const auto& d0 = rec.diagnostics.front();
    const double scale = std::sqrt(2 * d0.mass * d0.kinetic);
    for (std::size_t i = 0; i < rec.diagnostics.size(); ++i) {
      const auto& d = rec.diagnostics[i];
      momentum_growth[i] = scale > 0 ? momentum_change(d, d0, rec.config.physics.f0) / scale : NAN;
      if (std::isnan(r.disordered_at) && momentum_growth[i] > kDisorderMomentum) {
        r.disordered_at = d.t;
        r.disorder_cause = "momentum growth > " + num("%g", kDisorderMomentum);
      }
    }
  }
  // Second indicator: the particle-noise growth at the output times (HPM only), whichever of the
  // two fires first (study_runner.hpp).
  double noise0 = NAN;
  for (const auto& n : rec.noise)
    if (n.t == 0 && n.kinetic > 0) noise0 = n.noise_energy / n.kinetic;
  auto noise_growth_at = [&](const NoiseRow& n) { return n.kinetic > 0 ? n.noise_energy / n.kinetic / noise0 : NAN; };
  for (const auto& n : rec.noise) {
    const double g = noise_growth_at(n);
    if (std::isfinite(g)) r.noise_growth_max = std::isnan(r.noise_growth_max) ? g : std::max(r.noise_growth_max, g);
    if (g > kDisorderNoiseGrowth && !(r.disordered_at <= n.t)) {
      r.disordered_at = n.t;
      r.disorder_cause = "particle-noise growth > " + num("%g", kDisorderNoiseGrowth);
    }
  }
  for (double t : rec.config.output_times) {
    CaseRecord::OutputMetrics m;
    m.t = t;
    // The every-step maximum up to t: energy_abs_max of the last row at or before t (a row is
    // written at every output time).
    double worst = 0, growth = 0;
    for (std::size_t i = 0; i < rec.diagnostics.size(); ++i) {
      const auto& d = rec.diagnostics[i];
      if (d.t > t * (1 + 1e-12)) break;
      worst = std::max({worst, d.energy_abs_max, std::abs(d.energy_rel_error)});
      if (std::isfinite(momentum_growth[i])) growth = std::max(growth, momentum_growth[i]);
    }
    m.values["energy"] = worst;
    m.values["momentum_growth"] = growth;
    const LoopRow* finest = nullptr;
    for (const auto& l : rec.loops)
      if (l.ring == 0 && std::abs(l.t - t) <= 1e-9 * std::max(1.0, t) && (!finest || l.M > finest->M)) finest = &l;
    // Particle-noise energy relative to the kinetic energy at t, and its growth since t = 0
    // (HPM; absent for SPH, run.hpp).
    for (const auto& n : rec.noise)
      if (std::abs(n.t - t) <= 1e-9 * std::max(1.0, t)) {
        m.values["noise_energy"] = n.kinetic > 0 ? n.noise_energy / n.kinetic : NAN;
        m.values["noise_growth"] = noise_growth_at(n);
      }
    if (finest) {
      m.values["loop_turning_deg"] = finest->max_turning * 180 / M_PI;
      m.values["loop_segment_dx"] = finest->max_segment_dx;
    }
    for (const auto& p : rec.pv) {
      if (std::abs(p.t - t) > 1e-9 * std::max(1.0, t)) continue;
      m.values["ubar_pv_drift"] = p.drift_rms;
      m.values["ubar_pv_drift_max"] = p.drift_max;
      m.values["ubar_enstrophy_q2"] = p.q2_particles_rel;
      m.values["ubar_enstrophy_q3"] = p.q3_particles_rel;
      m.values["ubar_enstrophy_anomaly"] = p.qa2_particles_rel;
      m.values["ubar_enstrophy_q2_grid"] = p.q2_grid_rel;
      m.values["ubar_enstrophy_q3_grid"] = p.q3_grid_rel;
      m.values["ubar_enstrophy_anomaly_grid"] = p.qa2_grid_rel;
      // Stokes check of ring 0 at its finest resolution.
      const LoopPv* best = nullptr;
      for (const auto& l : p.loops)
        if (l.ring == 0 && (!best || l.M > best->M)) best = &l;
      if (best) {
        m.values["stokes_particles"] = best->stokes_particles;
        m.values["stokes_grid"] = best->stokes_grid_split;
        m.values["inside_change"] = static_cast<double>(best->inside_change);
      }
    }
    if (ref)
      for (const Snapshot& snap : rec.snapshots)
        if (std::abs(snap.t - t) <= 1e-9 * std::max(1.0, t))
          for (const auto& [key, v] : reference_errors(snap, *ref)) m.values[key] = v;
    r.metrics.push_back(std::move(m));
  }
  r.max_energy_error = rec.max_energy_rel_error;
  {
    const std::size_t n = rec.diagnostics.size(), bins = 2000;
    const std::size_t per = std::max<std::size_t>(1, (n + bins - 1) / bins);
    for (std::size_t a = 0; a < n; a += per) {
      std::size_t best = a;
      for (std::size_t b = a; b < std::min(n, a + per); ++b)
        if (std::abs(rec.diagnostics[b].energy_rel_error) > std::abs(rec.diagnostics[best].energy_rel_error)) best = b;
      r.energy_series.emplace_back(rec.diagnostics[best].t, rec.diagnostics[best].energy_rel_error);
    }
  }
  // Secular drift: the envelope of |dH| / available per revolution (or per 1/20 of the run
  // without rotation), and its least-squares slope against time in revolutions.
  if (!rec.diagnostics.empty()) {
    const double t_end = rec.diagnostics.back().t;
    const double period = std::isfinite(r.revolution_period) ? r.revolution_period : t_end / 20;
    std::map<long, double> env;
    for (const auto& d : rec.diagnostics) {
      if (d.t <= 0) continue;
      const long w = static_cast<long>(std::ceil(d.t / period - 1e-9)) - 1;
      env[w] = std::max(env[w], std::abs(d.energy_rel_error));
    }
    std::vector<double> x, y;
    for (const auto& [w, e] : env) {
      x.push_back(w + 0.5);
      y.push_back(e);
    }
    r.energy_drift_per_rev = slope(x, y);
    // How much of the largest error the linear trend accounts for over the whole run.
    r.energy_drift_share = x.size() >= 2 && r.max_energy_error > 0
                               ? r.energy_drift_per_rev * (x.back() - x.front() + 1) / r.max_energy_error
                               : NAN;
    const auto& d0 = rec.diagnostics.front();
    const double scale = std::sqrt(2 * d0.mass * d0.kinetic);
    double worst = 0;
    for (const auto& d : rec.diagnostics) worst = std::max(worst, momentum_change(d, d0, rec.config.physics.f0));
    r.momentum_drift = scale > 0 ? worst / scale : NAN;
  }
  r.steps = rec.steps;
  r.wall_seconds = rec.wall_seconds;
  r.steps_per_second = rec.steps_per_second;
  r.n_particles = rec.n_particles;
  r.n_tracers = rec.n_tracers;
  const double points = static_cast<double>(rec.n_particles + rec.n_tracers);
  r.ns_per_particle_step = rec.steps > 0 ? rec.wall_seconds / (rec.steps * points) * 1e9 : NAN;
  return r;
}

namespace {
nlohmann::json num_or_null(double v) { return number_or_null<nlohmann::json>(v); }
double num_from(const nlohmann::json& j) { return j.is_null() ? NAN : j.get<double>(); }
}  // namespace

nlohmann::json to_json(const CaseRecord& r) {
  nlohmann::json j;
  j["kelvin_case_record"] = 1;
  j["hash"] = r.hash;
  j["binary"] = r.binary;
  j["variant"] = r.variant;
  j["label"] = r.label;
  j["role"] = r.role;
  j["axis_values"] = nlohmann::json::array();
  for (const auto& [k, v] : r.axis_values) j["axis_values"].push_back({k, v});
  j["config"] = r.config;
  j["provenance"] = r.provenance;
  j["revolution_period"] = num_or_null(r.revolution_period);
  j["circulation"] = nlohmann::json::array();
  // [t, ring, M, C, e, S] of the central sum, then C, e, S of forward, fourth, spectral.
  for (const auto& c : r.circulation) {
    nlohmann::json row = {c.t, c.ring, c.M, c.circulation, c.rel_error, num_or_null(c.abs_sum)};
    for (const auto& v : c.other) {
      row.push_back(num_or_null(v.circulation));
      row.push_back(num_or_null(v.rel_error));
      row.push_back(num_or_null(v.abs_sum));
    }
    j["circulation"].push_back(row);
  }
  j["loops"] = nlohmann::json::array();
  for (const auto& l : r.loops)
    j["loops"].push_back({l.t, l.ring, l.M, l.length, l.area, l.max_turning, l.max_segment_dx});
  if (!r.patch.empty()) {
    j["patch"] = nlohmann::json::array();
    for (const auto& p : r.patch)
      j["patch"].push_back({p.t, p.cells, num_or_null(p.drift_rms), num_or_null(p.drift_max), num_or_null(p.qa2_rel),
                            num_or_null(p.depth_diff_rms), num_or_null(p.jacobian_min), num_or_null(p.jacobian_max),
                            p.folded});
  }
  j["metrics"] = nlohmann::json::array();
  for (const auto& m : r.metrics) {
    nlohmann::json v = nlohmann::json::object();
    for (const auto& [k, x] : m.values) v[k] = num_or_null(x);
    j["metrics"].push_back({{"t", m.t}, {"values", v}});
  }
  j["energy_series"] = nlohmann::json::array();
  for (const auto& [t, e] : r.energy_series) j["energy_series"].push_back({t, num_or_null(e)});
  j["max_energy_error"] = num_or_null(r.max_energy_error);
  j["energy_drift_per_rev"] = num_or_null(r.energy_drift_per_rev);
  j["energy_drift_share"] = num_or_null(r.energy_drift_share);
  j["momentum_drift"] = num_or_null(r.momentum_drift);
  j["disordered_at"] = num_or_null(r.disordered_at);
  j["disorder_cause"] = r.disorder_cause;
  j["noise_growth_max"] = num_or_null(r.noise_growth_max);
  j["dt"] = num_or_null(r.dt);
  j["steps"] = r.steps;
  j["wall_seconds"] = r.wall_seconds;
  j["steps_per_second"] = r.steps_per_second;
  j["ns_per_particle_step"] = num_or_null(r.ns_per_particle_step);
  j["n_particles"] = r.n_particles;
  j["n_tracers"] = r.n_tracers;
  j["checksum"] = record_checksum(j);
  return j;
}

std::string record_checksum(const nlohmann::json& record) {
  if (!record.is_object()) return {};
  nlohmann::json body = record;
  body.erase("checksum");
  return kelvin::fnv1a64_hex(body.dump());
}

std::string case_record_integrity_problem(const nlohmann::json& j) {
  if (!j.is_object()) return "not a JSON object";
  if (!j.contains("checksum") || !j["checksum"].is_string())
    return "no checksum (written by an older kelvin, or edited)";
  if (j["checksum"].get<std::string>() != record_checksum(j))
    return "its checksum " + j["checksum"].get<std::string>() + " does not match its content " + record_checksum(j) +
           " (edited or damaged)";
  if (!j.contains("config") || !j.contains("hash") || !j["hash"].is_string()) return "no configuration or hash";
  // The case's identity is the hash of its configuration (io/config_io.hpp config_hash): the
  // embedded configuration must hash to it.
  const std::string h = kelvin::fnv1a64_hex(j["config"].dump());
  if (h != j["hash"].get<std::string>())
    return "its embedded configuration hashes to " + h + ", not to its case hash " + j["hash"].get<std::string>() +
           " (edited)";
  return {};
}

CaseRecord case_record_from_json(const nlohmann::json& j) {
  if (!j.is_object() || j.value("kelvin_case_record", 0) != 1) throw StudyError("not a kelvin case record");
  CaseRecord r;
  r.hash = j.at("hash").get<std::string>();
  r.binary = j.at("binary").get<std::string>();
  r.variant = j.at("variant").get<std::string>();
  r.label = j.at("label").get<std::string>();
  r.role = j.value("role", std::string());
  for (const auto& a : j.at("axis_values"))
    r.axis_values.emplace_back(a.at(0).get<std::string>(), a.at(1).get<double>());
  r.config = j.at("config");
  r.provenance = j.at("provenance");
  r.revolution_period = num_from(j.at("revolution_period"));
  for (const auto& c : j.at("circulation")) {
    CirculationRow row{c.at(0).get<double>(), c.at(1).get<std::size_t>(), c.at(2).get<std::size_t>(),
                       num_from(c.at(3)),     num_from(c.at(4)),          c.size() > 5 ? num_from(c.at(5)) : NAN};
    // A record without the other quadratures leaves them NaN (never a silent 0).
    for (std::size_t q = 0; q < row.other.size(); ++q) {
      const std::size_t k = 6 + 3 * q;
      row.other[q] = c.size() >= k + 3
                         ? CirculationRow::Value{num_from(c.at(k)), num_from(c.at(k + 1)), num_from(c.at(k + 2))}
                         : CirculationRow::Value{NAN, NAN, NAN};
    }
    r.circulation.push_back(row);
  }
  for (const auto& l : j.at("loops"))
    r.loops.push_back({l.at(0).get<double>(), l.at(1).get<std::size_t>(), l.at(2).get<std::size_t>(), num_from(l.at(3)),
                       num_from(l.at(4)), num_from(l.at(5)), num_from(l.at(6))});
  if (j.contains("patch"))
    for (const auto& p : j.at("patch")) {
      PatchPvRow row;
      row.t = p.at(0).get<double>();
      row.cells = p.at(1).get<std::size_t>();
      row.drift_rms = num_from(p.at(2));
      row.drift_max = num_from(p.at(3));
      row.qa2_rel = num_from(p.at(4));
      row.depth_diff_rms = num_from(p.at(5));
      row.jacobian_min = num_from(p.at(6));
      row.jacobian_max = num_from(p.at(7));
      row.folded = p.at(8).get<long>();
      r.patch.push_back(row);
    }
  for (const auto& m : j.at("metrics")) {
    CaseRecord::OutputMetrics om;
    om.t = m.at("t").get<double>();
    for (auto it = m.at("values").begin(); it != m.at("values").end(); ++it) om.values[it.key()] = num_from(it.value());
    r.metrics.push_back(std::move(om));
  }
  for (const auto& e : j.at("energy_series")) r.energy_series.emplace_back(e.at(0).get<double>(), num_from(e.at(1)));
  r.max_energy_error = num_from(j.at("max_energy_error"));
  r.energy_drift_per_rev = num_from(j.at("energy_drift_per_rev"));
  r.energy_drift_share = num_from(j.at("energy_drift_share"));
  r.momentum_drift = num_from(j.at("momentum_drift"));
  r.disordered_at = j.contains("disordered_at") ? num_from(j.at("disordered_at")) : NAN;
  r.disorder_cause = j.value("disorder_cause", std::string());
  r.noise_growth_max = j.contains("noise_growth_max") ? num_from(j.at("noise_growth_max")) : NAN;
  r.dt = j.contains("dt") ? num_from(j.at("dt")) : NAN;
  r.steps = j.at("steps").get<long>();
  r.wall_seconds = j.at("wall_seconds").get<double>();
  r.steps_per_second = j.at("steps_per_second").get<double>();
  r.ns_per_particle_step = num_from(j.at("ns_per_particle_step"));
  r.n_particles = j.at("n_particles").get<std::size_t>();
  r.n_tracers = j.at("n_tracers").get<std::size_t>();
  return r;
}

std::optional<CaseRecord> load_case_record(const std::filesystem::path& work, const CaseSpec& c, std::string* warning) {
  const auto path = work / (c.hash + ".json");
  std::ifstream in(path);
  if (!in) return std::nullopt;
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    if (const std::string why = case_record_integrity_problem(j); !why.empty()) {
      if (warning) *warning = path.string() + ": " + why + "; the case is recomputed";
      return std::nullopt;
    }
    CaseRecord r = case_record_from_json(j);
    if (r.hash != c.hash || r.binary != binary_hash()) return std::nullopt;  // another build: recompute
    // Another thread count: spreading sums in another order, so the bits differ (threads.hpp).
    if (r.provenance.value("threads", 1) != solver_threads()) return std::nullopt;
    // Another SIMD target (KELVIN_SIMD): SSE2 rounds without FMA, so the bits differ too.
    if (r.provenance.value("simd_target", std::string()) != simd::target_name()) return std::nullopt;
    r.label = c.label;  // labels are presentation, not identity
    r.variant = c.variant;
    r.role = c.role;
    return r;
  } catch (const std::exception& e) {
    if (warning) *warning = path.string() + ": unreadable (" + e.what() + "); the case is recomputed";
    return std::nullopt;  // unreadable or from an older format: recompute
  }
}

CaseRecord run_or_load_case(const CaseSpec& c, const std::filesystem::path& work, const Provenance& prov,
                            bool* computed, const CaseProgress& progress, const reference::ReferenceSet* ref,
                            const StopQuery& stop, std::string* warning) {
  if (auto r = load_case_record(work, c, warning)) {
    if (computed) *computed = false;
    return *r;
  }
  RunOptions opts;
  opts.progress = progress;
  opts.stop = stop;
  const RunRecord rec = run_case(c.config, opts);
  // An unfinished run leaves no record: the case stays "to run" and a rerun starts it again.
  if (!rec.complete) throw std::runtime_error(rec.failure);
  CaseRecord r = make_case_record(c, rec, prov, ref);
  ensure_directory(work);
  // Snapshot text files (for the figures) beside the record, written before it, so a record
  // never exists without its snapshots.
  if (!rec.snapshots.empty()) {
    const auto dir = work / (c.hash + ".snapshots");
    ensure_directory(dir);
    const SnapshotMeta meta = make_snapshot_meta(rec.config, prov);
    for (const Snapshot& snap : rec.snapshots) write_files_atomic(dir, render_snapshot_text(snap, meta));
  }
  write_file_atomic(work / (c.hash + ".json"), to_json(r).dump(1) + "\n");
  if (computed) *computed = true;
  return r;
}

std::string GateVerdict::failed_checks() const {
  std::string s;
  for (const auto& c : checks)
    if (!c.passed) s += (s.empty() ? "" : ", ") + c.name;
  return s;
}

bool StudyResult::gate_ok() const {
  return std::all_of(gate.begin(), gate.end(), [](const GateVerdict& g) { return g.as_expected; });
}

namespace {

// The loop quadrature a circulation quantity names: "circulation" the central sum,
// "circulation_<name>" the quadrature of that name (solver/loops/loops.hpp); nullopt otherwise.
std::optional<Quadrature> circulation_quadrature(const std::string& q) {
  if (q == "circulation") return Quadrature::central;
  for (Quadrature k : kQuadratures)
    if (k != Quadrature::central && q == std::string("circulation_") + quadrature_name(k)) return k;
  return std::nullopt;
}

double quantity_at(const std::string& q, const CaseRecord& r, double t) {
  const std::optional<Quadrature> quad = circulation_quadrature(q);
  if (!quad) {
    for (const auto& m : r.metrics)
      if (std::abs(m.t - t) <= 1e-9 * std::max(1.0, t)) {
        auto it = m.values.find(q);
        return it == m.values.end() ? NAN : it->second;
      }
    return NAN;
  }
  // circulation: ring 0, finest M
  std::size_t best_M = 0;
  double e = NAN;
  for (const auto& c : r.circulation)
    if (c.ring == 0 && std::abs(c.t - t) <= 1e-9 * std::max(1.0, t) && c.M >= best_M) {
      best_M = c.M;
      e = c.value(*quad).rel_error;
    }
  return e;
}

std::vector<double> output_times(const CaseRecord& r) {
  std::vector<double> t;
  for (const auto& m : r.metrics) t.push_back(m.t);
  return t;
}

// The expected order of fit f for case r, with its reason.
ExpectedOrder fit_expectation(const FitSpec& f, const CaseRecord& r) {
  if (!f.order_from_integrator) return {f.order, f.reason};
  const std::string name = r.config.at("time").at("integrator").get<std::string>();
  const IntegratorInfo& info = find_integrator(name);
  return expected_order(f.quantity, f.axis, name, info.order, info.symplectic);
}

// "disordered at t = 2 revolutions" when case r broke down at or before time t, else "".
std::string disorder_at(const CaseRecord& r, double t) {
  if (!(r.disordered_at <= t * (1 + 1e-12))) return "";
  return "disordered at t = " + num("%.4g", revolutions(r.disordered_at, r.revolution_period)) + " revolutions (" +
         (r.disorder_cause.empty() ? "momentum growth > " + num("%g", kDisorderMomentum) : r.disorder_cause) + ")";
}

std::string axes_label(const CaseRecord& r, const std::string& skip) {
  std::string s;
  for (const auto& [k, v] : r.axis_values)
    if (k != skip) {
      std::ostringstream os;
      os << k << "=" << v;
      s += (s.empty() ? "" : " ") + os.str();
    }
  return s;
}

}  // namespace

StudyResult merge_study(const StudySpec& spec, const std::vector<CaseSpec>& cases,
                        const std::vector<CaseRecord>& records, const Provenance& prov) {
  StudyResult res;
  std::map<std::string, const CaseRecord*> by_hash;
  for (const auto& r : records) by_hash[r.hash] = &r;
  std::string missing;
  std::string all_hashes;
  for (const auto& c : cases) {
    all_hashes += c.hash;
    auto it = by_hash.find(c.hash);
    if (it == by_hash.end())
      missing += (missing.empty() ? "" : ", ") + std::to_string(c.index) + " (" + c.label + ")";
    else
      res.records.push_back(*it->second);
  }
  if (!missing.empty())
    throw StudyError(spec.file.string() + ": no record yet for case(s) " + missing +
                     "; run them first (kelvin study SPEC --case I, or without --merge)");

  ConvergenceTable& table = res.table;
  table.set_title(spec.title);
  table.set_provenance("command", prov.command_line);
  table.set_provenance("study", spec.file.string() + " (size " + spec.size + ")");
  table.set_provenance("study_hash", kelvin::hex64(kelvin::fnv1a64(all_hashes)));
  table.set_provenance("cases", std::to_string(cases.size()));
  table.set_provenance("commit", prov.commit);
  table.set_provenance("compiler", prov.compiler);
  table.set_provenance("flags", prov.flags);
  table.set_provenance("build_type", prov.build_type);
  table.set_provenance("threads", std::to_string(prov.threads));
  table.set_provenance("simd_target", simd::target_name());
  table.set_provenance("date", prov.date);
  table.set_provenance("host", prov.host);
  table.set_provenance("binary", binary_hash());
  std::set<std::string> commits;
  for (const auto& r : res.records) commits.insert(r.provenance.value("commit", "unknown"));
  if (commits.size() > 1) {
    std::string list;
    for (const auto& c : commits) list += (list.empty() ? "" : ", ") + c;
    table.add_note("cases were computed at different commits (same binary hash): " + list);
  }
  if (!spec.description.empty()) table.add_note(spec.description);

  // Timing cases (work precision) carry one M each and a short run: they are not fitted.
  std::vector<CaseRecord> fitted;
  for (const auto& r : res.records)
    if (r.role != "timing") fitted.push_back(r);
  for (const FitSpec& f : spec.fits) {
    if (f.axis == "M") {
      const Quadrature quad = circulation_quadrature(f.quantity).value_or(Quadrature::central);
      for (const auto& r : fitted) {
        std::string label = r.variant;
        const std::string extra = axes_label(r, "M");
        if (!extra.empty()) label += (label.empty() ? "" : " ") + extra;
        for (double t : output_times(r)) {
          Series s;
          s.quantity = f.quantity;
          s.axis = "M";
          s.t_revolutions = revolutions(t, r.revolution_period);
          s.variant = label;
          const ExpectedOrder ex = fit_expectation(f, r);
          s.p_expected = ex.order;
          s.p_reason = ex.reason;
          s.zero_limit = f.zero_limit;
          s.defect_k = f.defect_k;
          s.p_tolerance = f.tolerance;
          s.window_tolerance = f.window_tolerance;
          s.round_off_floor = f.floor;
          s.model = f.exponential ? ConvergenceModel::exponential : ConvergenceModel::power;
          const std::string disorder = disorder_at(r, t);
          for (const auto& c : r.circulation) {
            if (c.ring != 0 || std::abs(c.t - t) > 1e-9 * std::max(1.0, t)) continue;
            Point p;
            p.value = static_cast<double>(c.M);
            const CirculationRow::Value v = c.value(quad);
            p.error = v.rel_error;
            for (const auto& c0 : r.circulation)
              if (c0.ring == 0 && c0.M == c.M && c0.t == 0)
                p.round_off = circulation_round_off(c.M, v.abs_sum, c0.value(quad).abs_sum, c0.value(quad).circulation,
                                                    std::isfinite(r.dt) ? std::lround(t / r.dt) : 0);
            p.excluded = disorder;
            for (const auto& l : r.loops)
              if (l.ring == 0 && l.M == c.M && std::abs(l.t - t) <= 1e-9 * std::max(1.0, t)) {
                p.annotations = {{"length", l.length},
                                 {"max_turning_deg", l.max_turning * 180 / M_PI},
                                 {"max_segment_dx", l.max_segment_dx}};
              }
            s.points.push_back(p);
          }
          table.add(s);
        }
      }
    } else if (f.axis == "cells") {
      // The tracer patch, sub-sampled inside each run (solver/diagnostics/patch_pv.hpp). A
      // resolution whose cells have folded (|X_a| <= 0 somewhere) is excluded: the label map
      // is no longer invertible there, so h = h_o / |X_a| and the cell loops mean nothing.
      for (const auto& r : fitted) {
        std::string label = r.variant;
        const std::string extra = axes_label(r, "cells");
        if (!extra.empty()) label += (label.empty() ? "" : " ") + extra;
        for (double t : output_times(r)) {
          Series s;
          s.quantity = f.quantity;
          s.axis = "cells";
          s.t_revolutions = revolutions(t, r.revolution_period);
          s.variant = label;
          const ExpectedOrder ex = fit_expectation(f, r);
          s.p_expected = ex.order;
          s.p_reason = ex.reason;
          s.zero_limit = f.zero_limit;
          s.defect_k = f.defect_k;
          s.p_tolerance = f.tolerance;
          s.window_tolerance = f.window_tolerance;
          s.round_off_floor = f.floor;
          const std::string disorder = disorder_at(r, t);
          for (const auto& row : r.patch) {
            if (std::abs(row.t - t) > 1e-9 * std::max(1.0, t)) continue;
            Point p;
            p.value = static_cast<double>(row.cells);
            p.error = f.quantity == "patch_pv_drift"            ? row.drift_rms
                      : f.quantity == "patch_pv_drift_max"      ? row.drift_max
                      : f.quantity == "patch_enstrophy_anomaly" ? row.qa2_rel
                                                                : row.depth_diff_rms;
            p.excluded = !disorder.empty() ? disorder
                         : row.folded > 0  ? "folded: |X_a| <= 0 in " + std::to_string(row.folded) + " cells"
                                           : std::string();
            p.annotations = {{"jacobian_min", row.jacobian_min},
                             {"jacobian_max", row.jacobian_max},
                             {"folded", static_cast<double>(row.folded)}};
            s.points.push_back(p);
          }
          table.add(s);
        }
      }
    } else {
      // Group the cases that differ only in the fit axis.
      std::map<std::string, std::vector<const CaseRecord*>> groups;
      std::vector<std::string> order;
      for (const auto& r : fitted) {
        std::string label = r.variant;
        const std::string extra = axes_label(r, f.axis);
        if (!extra.empty()) label += (label.empty() ? "" : " ") + extra;
        if (!groups.count(label)) order.push_back(label);
        groups[label].push_back(&r);
      }
      for (const auto& label : order) {
        const auto& g = groups[label];
        for (double t : output_times(*g.front())) {
          Series s;
          s.quantity = f.quantity;
          s.axis = f.axis;
          s.t_revolutions = revolutions(t, g.front()->revolution_period);
          s.variant = label;
          const ExpectedOrder ex = fit_expectation(f, *g.front());
          s.p_expected = ex.order;
          s.p_reason = ex.reason;
          s.zero_limit = f.zero_limit;
          s.defect_k = f.defect_k;
          s.p_tolerance = f.tolerance;
          s.window_tolerance = f.window_tolerance;
          s.round_off_floor = f.floor;
          s.model = f.exponential ? ConvergenceModel::exponential : ConvergenceModel::power;
          for (const CaseRecord* r : g) {
            double v = NAN;
            for (const auto& [k, x] : r->axis_values)
              if (k == f.axis) v = x;
            Point p;
            p.value = v;
            p.error = quantity_at(f.quantity, *r, t);
            p.excluded = disorder_at(*r, t);
            s.points.push_back(p);
          }
          table.add(s);
        }
      }
    }
  }

  if (spec.work_precision.enabled)
    res.work_precision = std::make_shared<const WorkPrecisionTable>(
        build_work_precision(spec, res.records, table.provenance(), prov.threads));

  if (spec.gate.enabled) {
    const auto analyses = table.analyze();
    const double t_gate = spec.gate.revolutions;
    auto of_variant = [](const std::string& label, const std::string& var) {
      return label == var || label.rfind(var + " ", 0) == 0;
    };
    // The largest energy error at the gate time of a variant's cases (their finest level: the
    // smallest dt, the largest N; on an M axis the variant is one run).
    auto variant_energy = [&](const std::string& var) {
      const CaseRecord* best = nullptr;
      for (const auto& r : fitted) {
        if (r.variant != var) continue;
        if (!best) best = &r;
        for (const auto& [k, v] : r.axis_values)
          for (const auto& [k2, v2] : best->axis_values)
            if (k == k2 && ((k == "dt" && v < v2) || (k == "N" && v > v2))) best = &r;
      }
      if (!best) return kNaN;
      for (double t : output_times(*best))
        if (std::abs(revolutions(t, best->revolution_period) - t_gate) < 1e-6) return quantity_at("energy", *best, t);
      return kNaN;
    };
    const double energy_ref = std::isfinite(spec.gate.energy_factor) ? variant_energy(spec.gate.energy_reference) : NAN;
    for (const auto& var : spec.variants) {
      GateVerdict g;
      g.variant = var.name;
      g.expect = var.expect;
      std::vector<const SeriesAnalysis*> mine;
      for (const auto& a : analyses) {
        const Series& s = a.series;
        if (s.quantity != spec.gate.quantity || s.axis != spec.gate.axis) continue;
        if (!(std::abs(s.t_revolutions - t_gate) < 1e-6)) continue;
        if (of_variant(s.variant, var.name)) mine.push_back(&a);
      }
      if (mine.empty()) {
        g.checks.push_back({"order", false,
                            "no series for the gate (quantity " + spec.gate.quantity + ", axis " + spec.gate.axis +
                                ", T = " + num("%g", t_gate) + " revolutions)"});
      } else {
        // Order and limit: the first series of the variant (with a dt axis: the largest dt).
        const SeriesAnalysis& a = *mine.front();
        g.fit = a.fit;
        g.limit = a.limit;
        std::ostringstream os;
        if (a.fit.status == FitStatus::asymptotic) {
          os << "order " << num("%.4f", a.fit.order) << ", 95% CI [" << num("%.4f", a.fit.ci_low) << ", "
             << num("%.4f", a.fit.ci_high) << "]";
          if (a.fit.dof() < kMinDegreesOfFreedom)
            os << ", " << a.fit.dof() << " degree(s) of freedom: too few to judge (at least " << kMinDegreesOfFreedom
               << ")";
        } else {
          os << to_string(a.fit.status) << (a.fit.note.empty() ? "" : ": " + a.fit.note);
        }
        if (a.series.model == ConvergenceModel::exponential) {
          // A spectral sum has no order to bound: it must converge exponentially or have reached
          // its round-off bound (convergence.hpp, "Exponential model").
          // Passes also when the rate on the way is algebraic but the finest level has reached
          // its round-off bound: the sum has converged as far as the arithmetic allows.
          const bool finest_at_round_off =
              !a.points.empty() && a.points.back().drop_reason.rfind("at round-off", 0) == 0;
          const bool ok =
              a.fit.status == FitStatus::exponential || a.fit.status == FitStatus::round_off || finest_at_round_off;
          std::string d = std::string(to_string(a.fit.status)) + (a.fit.note.empty() ? "" : ": " + a.fit.note);
          if (finest_at_round_off && a.fit.status != FitStatus::round_off)
            d += "; finest level at round-off (" + a.points.back().drop_reason + ")";
          if (a.fit.status == FitStatus::exponential)
            d = "exponential rate " + num("%.4g", a.fit.rate) + ", 95% CI [" + num("%.4g", a.fit.rate_ci_low) + ", " +
                num("%.4g", a.fit.rate_ci_high) + "]";
          g.checks.push_back({"convergence", ok, d});
        } else {
          g.checks.push_back({"order", within(a.fit, spec.gate.low, spec.gate.high), os.str()});
        }
        if (a.series.zero_limit) {
          const Extrapolation& x = a.limit;
          std::string d = "e_inf = " + num("%.3e", x.e_inf) + " +- " + num("%.2e", x.u);
          if (x.status == LimitStatus::not_tested)
            d = "not tested: " + x.note;
          else
            d += ": " + x.note;
          g.checks.push_back({"defect", x.status == LimitStatus::consistent, d});
        }
        if (spec.gate.dt_consistency) {
          // Every pair of dt: |e_inf(a) - e_inf(b)| <= k sqrt(u_a^2 + u_b^2) + b_a + b_b.
          bool ok = mine.size() >= 2;
          std::string d = ok ? "" : "needs the gate series at >= 2 dt, has " + std::to_string(mine.size());
          for (std::size_t i = 0; i < mine.size(); ++i)
            for (std::size_t j = i + 1; j < mine.size(); ++j) {
              const Extrapolation &x = mine[i]->limit, &y = mine[j]->limit;
              const double diff = std::abs(x.e_inf - y.e_inf);
              const double bound = x.k * std::hypot(x.u, y.u) + x.round_off + y.round_off;
              const bool pair_ok = diff <= bound;  // false for NaN: an untested series fails
              ok = ok && pair_ok;
              if (!pair_ok || d.empty())
                d += (d.empty() ? "" : "; ") + mine[i]->series.variant + " vs " + mine[j]->series.variant +
                     ": |de_inf| = " + num("%.3g", diff) + (pair_ok ? " <= " : " > ") + num("%.3g", bound);
            }
          g.checks.push_back({"dt-consistency", ok, d});
        }
      }
      if (spec.gate.energy_enabled()) {
        g.energy = variant_energy(var.name);
        bool ok = std::isfinite(g.energy);
        std::string d = "max |dH|/available = " + num("%.3e", g.energy);
        if (std::isfinite(spec.gate.energy_max)) {
          ok = ok && g.energy <= spec.gate.energy_max;
          d += (g.energy <= spec.gate.energy_max ? " <= " : " > ") + num("%.3g", spec.gate.energy_max);
        }
        if (std::isfinite(spec.gate.energy_factor)) {
          const double lim = spec.gate.energy_factor * energy_ref;
          ok = ok && g.energy <= lim;
          d += std::string(g.energy <= lim ? " <= " : " > ") + num("%g", spec.gate.energy_factor) + " x " +
               spec.gate.energy_reference + "'s " + num("%.3e", energy_ref);
        }
        g.checks.push_back({"energy", ok, d});
      }
      g.passed = !g.checks.empty() &&
                 std::all_of(g.checks.begin(), g.checks.end(), [](const GateCheck& c) { return c.passed; });
      std::string failed, passed;
      for (const auto& c : g.checks)
        (c.passed ? passed : failed) += std::string((c.passed ? passed : failed).empty() ? "" : "; ") + c.name +
                                        (c.passed ? " ok" : " FAILED") + " (" + c.detail + ")";
      g.detail = failed.empty() ? passed : failed + (passed.empty() ? "" : "; " + passed);
      g.as_expected = var.expect == "any" || (var.expect == "pass") == g.passed;
      res.gate.push_back(g);
    }
  }
  return res;
}

namespace {

// The cases, one row each: cases.csv (every number exact but the timings, %.6g; the hash,
// particle and tracer counts, the disorder time) and the Cases table of report.md.
text::Table cases_table(const StudyResult& r) {
  using text::Align;
  using text::Cell;
  auto csv = [](const char* name) { return text::Column{name, "", "", Align::right, true, false, false}; };
  text::Table t({{"index", "#"},
                 {"label", "case", "", Align::none},
                 csv("hash"),
                 {"steps", "steps"},
                 {"wall_seconds", "wall [s]"},
                 {"steps_per_second", "steps/s"},
                 {"ns_per_particle_step", "ns per point-step"},
                 csv("n_particles"),
                 csv("n_tracers"),
                 {"max_energy_error", "max |dH|/avail"},
                 {"energy_drift_per_rev", "drift /rev"},
                 {"energy_drift_share", "drift share"},
                 {"momentum_drift", "momentum drift"},
                 {"noise_growth_max", "noise growth"},
                 csv("disordered_at_revolutions"),
                 {"disorder", "disorder", "", Align::left}});
  for (std::size_t i = 0; i < r.records.size(); ++i) {
    const auto& c = r.records[i];
    const bool ordered = std::isnan(c.disordered_at);
    const std::string disorder = ordered ? std::string() : disorder_at(c, c.disordered_at);
    t.add_row(
        {Cell::text(std::to_string(i)),
         Cell::per_format(Cell::text(c.label.empty() ? "—" : c.label), Cell::text(c.label), Cell::text(c.label)),
         Cell::text(c.hash), Cell::text(std::to_string(c.steps)), Cell::number(c.wall_seconds, "%.2f", "%.6g"),
         Cell::number(c.steps_per_second, "%.0f", "%.6g"), Cell::number(c.ns_per_particle_step, "%.1f", "%.6g"),
         Cell::text(std::to_string(c.n_particles)), Cell::text(std::to_string(c.n_tracers)),
         Cell::number(c.max_energy_error, "%.3e"), Cell::number(c.energy_drift_per_rev, "%.2e"),
         Cell::number(c.energy_drift_share, "%.2f"), Cell::number(c.momentum_drift, "%.2e"),
         Cell::number(c.noise_growth_max, "%.3g"),
         Cell::number(revolutions(c.disordered_at, c.revolution_period), "%g"),
         Cell::per_format(Cell::text(ordered ? "ordered" : "**" + disorder + "**"),
                          Cell::text(ordered ? "ordered" : disorder), Cell::text(ordered ? "ordered" : disorder))});
  }
  return t;
}

std::string gate_md(const StudySpec& spec, const StudyResult& r) {
  std::ostringstream os;
  bool exponential = false;
  for (const auto& f : spec.fits)
    exponential = exponential || (f.quantity == spec.gate.quantity && f.axis == spec.gate.axis && f.exponential);
  os << "Gate: " << spec.gate.quantity << " in " << spec.gate.axis << " at T = " << spec.gate.revolutions
     << " revolutions. A variant passes only if every check passes: ";
  if (exponential)
    os << "convergence (the exponential model: an exponential rate whose 95% CI lies above 0, `at round-off`, "
          "or the finest level at its round-off bound)";
  else
    os << "order (an asymptotic fit with at least " << kMinDegreesOfFreedom
       << " degrees of freedom whose 95% confidence interval lies inside [" << spec.gate.low << ", " << spec.gate.high
       << "])";
  bool limit = false;
  for (const auto& f : spec.fits)
    limit = limit || (f.quantity == spec.gate.quantity && f.axis == spec.gate.axis && f.zero_limit);
  if (limit)
    os << "; defect (the Richardson limit e_inf of the signed error, with the expected order, consistent with 0: "
          "|e_inf| <= k u + b, u its change with one level less, b its round-off bound)";
  if (spec.gate.dt_consistency) os << "; dt-consistency (e_inf agrees across dt within k sqrt(u1^2 + u2^2) + b1 + b2)";
  if (std::isfinite(spec.gate.energy_max))
    os << "; energy (largest |H - H(0)| / available energy up to the gate time, every step, <= " << spec.gate.energy_max
       << ")";
  if (std::isfinite(spec.gate.energy_factor))
    os << "; energy (largest |H - H(0)| / available energy up to the gate time, every step, <= "
       << spec.gate.energy_factor << " x that of " << spec.gate.energy_reference << ")";
  os << ".\n\n";
  using text::Cell;
  auto col = [](const char* name) { return text::Column{name, "", "", text::Align::none}; };
  text::Table t({col("variant"), col("order"), col("e_inf"), col("checks"), col("gate"), col("failed"), col("expected"),
                 col("verdict")});
  for (const auto& g : r.gate) {
    const std::string order =
        g.fit.status == FitStatus::asymptotic
            ? num("%.4f", g.fit.order) + " [" + num("%.4f", g.fit.ci_low) + ", " + num("%.4f", g.fit.ci_high) + "]"
            : std::string(to_string(g.fit.status));
    const std::string einf = g.limit.status == LimitStatus::not_tested
                                 ? std::string("—")
                                 : num("%.2e", g.limit.e_inf) + " ± " + num("%.1e", g.limit.u) + " (" +
                                       std::string(to_string(g.limit.status)) + ")";
    std::string detail = g.detail;
    for (char& ch : detail)
      if (ch == '|') ch = '/';
    t.add_row({Cell::text(g.variant.empty() ? "—" : g.variant), Cell::text(order), Cell::text(einf), Cell::text(detail),
               Cell::text(g.passed ? "pass" : "fail"), Cell::text(g.failed_checks().empty() ? "—" : g.failed_checks()),
               Cell::text(g.expect), Cell::text(g.as_expected ? "as expected" : "**UNEXPECTED**")});
  }
  os << t.markdown();
  os << "\nOverall: " << (r.gate_ok() ? "every verdict as expected." : "**at least one verdict is unexpected.**")
     << "\n";
  return os.str();
}

nlohmann::json gate_json(const StudySpec& spec, const StudyResult& r) {
  nlohmann::json j;
  j["quantity"] = spec.gate.quantity;
  j["axis"] = spec.gate.axis;
  j["revolutions"] = spec.gate.revolutions;
  j["low"] = spec.gate.low;
  j["high"] = spec.gate.high;
  j["dt_consistency"] = spec.gate.dt_consistency;
  j["energy_max"] = num_or_null(spec.gate.energy_max);
  j["energy_factor"] = num_or_null(spec.gate.energy_factor);
  j["energy_reference"] = spec.gate.energy_reference;
  j["ok"] = r.gate_ok();
  j["verdicts"] = nlohmann::json::array();
  for (const auto& g : r.gate) {
    nlohmann::json checks = nlohmann::json::array();
    for (const auto& c : g.checks) checks.push_back({{"name", c.name}, {"passed", c.passed}, {"detail", c.detail}});
    j["verdicts"].push_back({{"variant", g.variant},
                             {"expect", g.expect},
                             {"passed", g.passed},
                             {"as_expected", g.as_expected},
                             {"order", num_or_null(g.fit.order)},
                             {"ci_low", num_or_null(g.fit.ci_low)},
                             {"ci_high", num_or_null(g.fit.ci_high)},
                             {"status", std::string(to_string(g.fit.status))},
                             {"e_inf", num_or_null(g.limit.e_inf)},
                             {"e_inf_u", num_or_null(g.limit.u)},
                             {"e_inf_roundoff", num_or_null(g.limit.round_off)},
                             {"e_inf_bound", num_or_null(g.limit.bound)},
                             {"limit", std::string(to_string(g.limit.status))},
                             {"energy", num_or_null(g.energy)},
                             {"failed", g.failed_checks()},
                             {"checks", checks},
                             {"detail", g.detail}});
  }
  return j;
}

}  // namespace

std::vector<std::string> write_study_outputs(const std::filesystem::path& out, const StudySpec& spec,
                                             const StudyResult& result, const Provenance& prov,
                                             const std::filesystem::path& work) {
  bool copied_snapshots = false;
  const std::string prov_lines = text::comment_lines("# ", result.table.provenance());
  std::vector<std::pair<std::string, std::string>> files;
  files.emplace_back("errors.csv", format_errors_csv(result.table));
  files.emplace_back("fits.csv", format_fits_csv(result.table));
  const text::Table cases = cases_table(result);
  files.emplace_back("cases.csv", prov_lines + cases.csv());
  const std::string conv_md = format_markdown(result.table);
  files.emplace_back("convergence.md", conv_md);
  files.emplace_back("convergence.tex", format_latex(result.table));
  files.emplace_back("convergence.json", format_json(result.table));
  files.emplace_back("plot_data.dat", format_plot_data(result.table));
  files.emplace_back("plot_index.dat", format_plot_index(result.table));
  {
    // Energy error against time, one block per case (gnuplot `index i` = case i).
    std::string es = prov_lines + "# energy error (H(t) - H(0)) / available energy against time, one block per case\n";
    for (std::size_t i = 0; i < result.records.size(); ++i) {
      const auto& c = result.records[i];
      if (i > 0) es += "\n\n";
      es += "# index " + std::to_string(i) + ": " + c.label + "\n# t revolutions energy_rel_error\n";
      for (const auto& [t, e] : c.energy_series)
        es += num("%.10g", t) + " " + num("%.10g", revolutions(t, c.revolution_period)) + " " + num("%.10g", e) + "\n";
    }
    files.emplace_back("energy_series.dat", es);
  }
  std::string report = "# " + spec.title + "\n\n";
  if (!spec.description.empty()) report += spec.description + "\n\n";
  report += "Reproduce: `kelvin study " + spec.file.string() + (spec.size == "smoke" ? " --size smoke" : "") +
            " --out DIR` (this run: `" + prov.command_line + "`).\n\n";
  if (spec.gate.enabled) {
    report += "## Gate\n\n" + gate_md(spec, result) + "\n";
    files.emplace_back("gate.md", gate_md(spec, result));
    nlohmann::json gj = gate_json(spec, result);
    // Which study wrote it: `kelvin report` shows a gate only beside the convergence.json of
    // the same study hash.
    for (const auto& [k, v] : result.table.provenance())
      if (k == "study_hash") gj["study_hash"] = v;
    files.emplace_back("gate.json", gj.dump(2) + "\n");
  }
  if (result.work_precision) {
    const WorkPrecisionTable& wp = *result.work_precision;
    files.emplace_back("work_precision.md", format_work_precision_markdown(wp));
    files.emplace_back("work_precision.csv", format_work_precision_csv(wp));
    files.emplace_back("work_precision.tex", format_work_precision_latex(wp));
    files.emplace_back("work_precision.json", format_work_precision_json(wp));
    files.emplace_back("work_precision.dat", format_work_precision_plot(wp));
    report += "## Work precision\n\n";
    for (const auto& n : wp.notes) report += n + "\n\n";
    report += work_precision_markdown_rows(wp) + "\n" + reading_paragraph(wp) + "\n\n";
  }
  if (spec.points_needed.enabled) {  // studies/points_needed.hpp
    const auto pn = format_points_needed(spec.points_needed, build_points_needed(spec.points_needed, result.table),
                                         result.table);
    for (const auto& f : pn) files.push_back(f);
    const std::string& md = pn[0].second;
    report += "## Points needed\n\n" + md.substr(md.find("The fewest points")) + "\n";
  }
  report += "## Cases\n\n" + cases.markdown() + "\n## Convergence\n\n" + conv_md;
  files.emplace_back("report.md", report);
  ensure_directory(out);
  write_files_atomic(out, files);
  // A study's optional files that this run did not write are a previous run's (a gate or a
  // work-precision table since removed, or another study written into the same folder): stale,
  // so removed, and only these names, never a file a study does not write.
  for (const char* name : {"gate.md", "gate.json", "points_needed.md", "points_needed.csv", "work_precision.md", "work_precision.csv", "work_precision.tex",
                           "work_precision.json", "work_precision.dat"}) {
    if (std::any_of(files.begin(), files.end(), [&](const auto& f) { return f.first == name; })) continue;
    std::error_code ec;
    if (std::filesystem::is_regular_file(out / name, ec)) std::filesystem::remove(out / name, ec);
  }
  // Snapshot text files of the cases (figures): <work>/<hash>.snapshots/* -> <out>/snapshots/<label>/.
  for (std::size_t i = 0; i < result.records.size(); ++i) {
    const auto src = work / (result.records[i].hash + ".snapshots");
    std::error_code ec;
    if (!std::filesystem::is_directory(src, ec)) continue;
    std::string label = result.records[i].label.empty() ? spec.name : result.records[i].label;
    for (char& ch : label)
      if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '-' && ch != '_' && ch != '.') ch = '_';
    std::vector<std::pair<std::string, std::string>> snaps;
    for (const auto& e : std::filesystem::directory_iterator(src))
      if (e.is_regular_file()) {
        std::ifstream in(e.path(), std::ios::binary);
        std::ostringstream ss;
        ss << in.rdbuf();
        snaps.emplace_back(e.path().filename().string(), ss.str());
      }
    const auto dst = out / "snapshots" / (result.records.size() == 1 ? std::string() : label);
    std::filesystem::create_directories(dst);
    write_files_atomic(dst, snaps);
    copied_snapshots = true;
  }
  std::vector<std::string> names;
  for (const auto& [n, c] : files) names.push_back(n);
  if (copied_snapshots) names.push_back("snapshots/");
  return names;
}

}  // namespace kelvin::study
