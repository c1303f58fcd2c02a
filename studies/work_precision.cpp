// The work-precision table: rows from the study and timing cases, cost attribution, writers.
// See work_precision.hpp.
#include "studies/work_precision.hpp"

#include "io/text.hpp"
#include "studies/convergence_writers.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <tuple>

namespace kelvin::study {
namespace {

using text::Cell;
using text::Column;

std::string g17(double v) { return std::isfinite(v) ? text::exact(v) : std::string(); }

bool same_time(double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(1.0, std::abs(b)); }

double axis_value(const CaseRecord& r, const std::string& name) {
  for (const auto& [k, v] : r.axis_values)
    if (k == name) return v;
  return NAN;
}

// The record's variant and inter-case axes except M: the key that pairs a study case with its
// timing cases.
std::string pair_key(const CaseRecord& r) {
  std::string k = r.variant;
  for (const auto& [name, v] : r.axis_values)
    if (name != "M") k += "|" + name + "=" + g17(v);
  return k;
}

long config_int(const nlohmann::json& c, const char* sec, const char* key) {
  if (c.contains(sec) && c[sec].contains(key) && c[sec][key].is_number()) return c[sec][key].get<long>();
  return 0;
}

std::string t_text(double T) { return text::number("%g", T); }

bool has_variants(const WorkPrecisionTable& t) {
  for (const auto& r : t.rows)
    if (!r.variant.empty()) return true;
  return false;
}

const WorkPrecisionAt* at_time(const WorkPrecisionRow& r, double T) {
  for (const auto& a : r.at)
    if (same_time(a.t_revolutions, T)) return &a;
  return nullptr;
}

std::string seconds_text(double s) {
  if (!std::isfinite(s)) return "?";
  if (s < 1) return text::number("%.3g s", s);
  return text::number("%.1f s", s);
}

}  // namespace

double attributed_cost(double timing_wall_seconds, long timing_steps, long steps_to_T) {
  if (timing_steps <= 0 || !std::isfinite(timing_wall_seconds)) return NAN;
  return timing_wall_seconds / static_cast<double>(timing_steps) * static_cast<double>(steps_to_T);
}

WorkPrecisionTable build_work_precision(const StudySpec& spec, const std::vector<CaseRecord>& records,
                                        const std::vector<std::pair<std::string, std::string>>& provenance,
                                        int threads) {
  WorkPrecisionTable t;
  t.title = "Work-precision: circulation and energy error against cost, per particle count N and loop resolution M";
  t.provenance = provenance;
  t.timing_revolutions = spec.work_precision.timing_revolutions;
  t.threads = threads;
  // Timing cases by (pairing key, M).
  std::map<std::pair<std::string, std::size_t>, const CaseRecord*> timing;
  for (const auto& r : records)
    if (r.role == "timing") timing[{pair_key(r), static_cast<std::size_t>(std::lround(axis_value(r, "M")))}] = &r;
  std::vector<double> times;
  for (const auto& r : records) {
    if (r.role == "timing") continue;
    const double dt = r.config.at("time").at("dt").get<double>();
    const long N = std::lround(axis_value(r, "N"));
    std::vector<std::size_t> Ms;
    for (const auto& c : r.circulation)
      if (c.ring == 0 && std::find(Ms.begin(), Ms.end(), c.M) == Ms.end()) Ms.push_back(c.M);
    std::sort(Ms.begin(), Ms.end());
    for (std::size_t M : Ms) {
      const auto it = timing.find({pair_key(r), M});
      if (it == timing.end())
        throw StudyError("work-precision: no timing case for " + (r.label.empty() ? spec.name : r.label) +
                         " with M = " + std::to_string(M) + "; run every case of the study first");
      const CaseRecord& tc = *it->second;
      WorkPrecisionRow row;
      row.variant = r.variant;
      row.N = N;
      row.n_particles = r.n_particles;
      row.grid = r.config.at("method").at("name").get<std::string>() == "hpm" ? config_int(r.config, "hpm", "grid") : 0;
      row.M = M;
      row.timing_steps = tc.steps;
      row.timing_wall_seconds = tc.wall_seconds;
      row.seconds_per_step = tc.steps > 0 ? tc.wall_seconds / static_cast<double>(tc.steps) : NAN;
      row.ns_per_point_step = row.seconds_per_step / static_cast<double>(tc.n_particles + tc.n_tracers) * 1e9;
      row.study_tracers = r.n_tracers;
      row.study_seconds_per_step = r.steps > 0 ? r.wall_seconds / static_cast<double>(r.steps) : NAN;
      for (const auto& m : r.metrics) {
        WorkPrecisionAt a;
        a.t_revolutions = std::round(m.t / r.revolution_period * 1e9) / 1e9;
        a.steps = std::lround(m.t / dt);
        a.circulation_error = NAN;
        for (const auto& c : r.circulation)
          if (c.ring == 0 && c.M == M && same_time(c.t, m.t)) a.circulation_error = c.rel_error;
        const auto e = m.values.find("energy");
        a.energy_error = e == m.values.end() ? NAN : e->second;
        a.cost_seconds = attributed_cost(tc.wall_seconds, tc.steps, a.steps);
        row.at.push_back(a);
        if (std::none_of(times.begin(), times.end(), [&](double x) { return same_time(x, a.t_revolutions); }))
          times.push_back(a.t_revolutions);
      }
      t.rows.push_back(std::move(row));
    }
  }
  std::sort(times.begin(), times.end());
  t.times = times;
  std::stable_sort(t.rows.begin(), t.rows.end(), [](const WorkPrecisionRow& a, const WorkPrecisionRow& b) {
    return std::tie(a.N, a.M) < std::tie(b.N, b.M);
  });
  // Variants keep their order of first appearance (a stable partition by variant).
  std::vector<std::string> order;
  for (const auto& r : records)
    if (r.role != "timing" && std::find(order.begin(), order.end(), r.variant) == order.end())
      order.push_back(r.variant);
  std::stable_sort(t.rows.begin(), t.rows.end(), [&](const WorkPrecisionRow& a, const WorkPrecisionRow& b) {
    return std::find(order.begin(), order.end(), a.variant) < std::find(order.begin(), order.end(), b.variant);
  });
  // Timing noise: the timing case with the study case's own ring has the same points; the
  // spread of their per-step costs says how far to trust a cost difference.
  double worst = 0;
  int compared = 0;
  for (const auto& row : t.rows)
    if (row.M == row.study_tracers && row.seconds_per_step > 0 && row.study_seconds_per_step > 0) {
      worst = std::max(worst, std::abs(row.study_seconds_per_step / row.seconds_per_step - 1));
      ++compared;
    }
  t.notes.push_back(cost_note(t));
  if (compared > 0)
    t.notes.push_back(
        "Timing noise: for each N the timing case with M = " + std::to_string(t.rows.front().study_tracers) +
        " tracers has the same particles and tracers as the study case; their costs per step differ "
        "by at most " +
        text::number("%.0f", 100 * worst) + "% (" + std::to_string(compared) +
        " pairs). Cost differences smaller than that are noise.");
  return t;
}

std::string cost_note(const WorkPrecisionTable& t) {
  return "Cost: wall-clock seconds of the time-stepping loop (kicks, drifts, the field evaluation, the diagnostics "
         "every 10 steps and the PV sampling at output times; not the set-up) of a run with N^2 particles and a ring "
         "of exactly M tracers, measured over " +
         text::number("%g", t.timing_revolutions) +
         " revolution(s) (the timing case, its own ring, not sub-sampled) and scaled to the steps to T: cost(T) = "
         "wall / steps x steps(T). The errors come from the study case of the same N (ring 0 sub-sampled to M; "
         "tracers are passive, so this is the error of a ring of M tracers). Threads: " +
         std::to_string(t.threads) +
         ". The wall times were taken on a shared machine (other jobs running): expect differences of tens of "
         "percent from run to run.";
}

std::optional<WorkPrecisionRow> cheapest_for(const WorkPrecisionTable& t, double target, double T) {
  std::optional<WorkPrecisionRow> best;
  double best_cost = INFINITY;
  const std::string variant = t.rows.empty() ? std::string() : t.rows.front().variant;
  for (const auto& r : t.rows) {
    if (r.variant != variant) continue;
    const WorkPrecisionAt* a = at_time(r, T);
    if (!a || !(std::abs(a->circulation_error) <= target) || !std::isfinite(a->cost_seconds)) continue;
    if (a->cost_seconds < best_cost) {
      best_cost = a->cost_seconds;
      best = r;
    }
  }
  return best;
}

std::optional<WorkPrecisionRow> smallest_M_for(const WorkPrecisionTable& t, long N, double target, double T) {
  const std::string variant = t.rows.empty() ? std::string() : t.rows.front().variant;
  std::optional<WorkPrecisionRow> best;
  for (const auto& r : t.rows) {
    if (r.variant != variant || r.N != N) continue;
    const WorkPrecisionAt* a = at_time(r, T);
    if (!a || !(std::abs(a->circulation_error) <= target)) continue;
    if (!best || r.M < best->M) best = r;
  }
  return best;
}

std::string reading_paragraph(const WorkPrecisionTable& t) {
  if (t.rows.empty() || t.times.empty()) return "";
  std::string out =
      "How to read it: pick the target error on the vertical axis and take the leftmost point at or below it; "
      "its N and M are the cheapest resolution that reaches it. Along one curve (fixed N) M grows: the error "
      "falls as M^-2 while the cost grows only by the tracers' share of the points. Mind what |e_M| is: the "
      "circulation defect of the loop in the flow that N resolves (the loop quadrature), not the error of that "
      "flow. A coarse N smooths the flow (alpha = 2 dx), the loop deforms less, and |e_M| is smaller, so the "
      "cheapest point overall tends to be the coarsest N. Choose N for the accuracy of the flow first (the depth "
      "and PV errors against the Eulerian reference, pv study), then read off the M that N needs and its cost.";
  std::vector<double> Ts = {t.times.front()};
  if (t.times.size() > 1) Ts.push_back(t.times.back());
  std::vector<long> Ns;
  const std::string variant = t.rows.front().variant;
  for (const auto& r : t.rows)
    if (r.variant == variant && std::find(Ns.begin(), Ns.end(), r.N) == Ns.end()) Ns.push_back(r.N);
  for (double T : Ts) {
    out += " At T = " + t_text(T) + ":";
    // Targets with the same answer share one clause: "to reach |e_M| = 1e-04 or 1e-05, ...".
    std::vector<std::pair<std::string, std::string>> clauses;  // (targets, answer)
    for (double target : {1e-4, 1e-5, 1e-6}) {
      const auto best = cheapest_for(t, target, T);
      std::string answer = "no (N, M) of the table suffices";
      if (best) {
        const WorkPrecisionAt* a = at_time(*best, T);
        answer = "the cheapest choice is N = " + std::to_string(best->N) + "^2, M = " + std::to_string(best->M) + " (" +
                 seconds_text(a->cost_seconds) + ", |e_M| = " + text::number("%.2e", std::abs(a->circulation_error)) +
                 ")";
      }
      if (!clauses.empty() && clauses.back().second == answer)
        clauses.back().first += " or " + text::number("%.0e", target);
      else
        clauses.emplace_back(text::number("%.0e", target), answer);
    }
    for (std::size_t i = 0; i < clauses.size(); ++i)
      out += std::string(i > 0 ? ";" : "") + " to reach |e_M| = " + clauses[i].first + ", " + clauses[i].second;
    out += ". For a given N, the smallest M with |e_M| <= 1e-05 at T = " + t_text(T) + " and its cost: ";
    for (std::size_t i = 0; i < Ns.size(); ++i) {
      const auto r = smallest_M_for(t, Ns[i], 1e-5, T);
      out += (i > 0 ? "; " : "") + ("N = " + std::to_string(Ns[i]) + "^2: ");
      if (!r)
        out += "none of its M";
      else
        out += "M = " + std::to_string(r->M) + " (" + seconds_text(at_time(*r, T)->cost_seconds) + ")";
    }
    out += ".";
  }
  return out;
}

namespace {

// The one table behind the Markdown, CSV and LaTeX forms (io/text.hpp): the reader's columns in
// all three, the signed error and step counts in the CSV only.
text::Table work_precision_table(const WorkPrecisionTable& t) {
  const bool variants = has_variants(t);
  std::vector<Column> cols;
  // The variant column: always in the CSV, in the reader's tables only when there are variants.
  cols.push_back({"variant", "variant", "Variant", text::Align::left, true, variants, variants});
  cols.push_back({"N", "N", "$N$"});
  cols.push_back({"n_particles", "particles", "Particles"});
  cols.push_back({"grid", "grid", "Grid"});
  cols.push_back({"M", "M", "$M$"});
  for (double T : t.times) {
    const std::string s = "_T" + t_text(T), tt = t_text(T);
    cols.push_back({"steps" + s, "", "", text::Align::right, true, false, false});
    cols.push_back({"circulation_error" + s, "", "", text::Align::right, true, false, false});
    cols.push_back({"abs_circulation_error" + s, "|e_M| T=" + tt, "$|e_M|$, $T=" + tt + "$"});
    cols.push_back({"energy_error" + s, "energy err. T=" + tt, "Energy, $T=" + tt + "$"});
    cols.push_back({"cost_seconds" + s, "cost to T=" + tt + " [s]", "Cost [s], $T=" + tt + "$"});
  }
  cols.push_back({"seconds_per_step", "cost per step [ms]", "ms/step", text::Align::right, false, true, true});
  cols.push_back({"seconds_per_step", "", "", text::Align::right, true, false, false});
  cols.push_back({"ns_per_point_step", "ns per point-step", "ns/point-step"});
  cols.push_back({"timing_run", "timing run [s]", "", text::Align::right, false, true, false});
  cols.push_back({"timing_steps", "", "", text::Align::right, true, false, false});
  cols.push_back({"timing_wall_seconds", "", "", text::Align::right, true, false, false});
  cols.push_back({"study_tracers", "", "", text::Align::right, true, false, false});
  cols.push_back({"study_seconds_per_step", "", "", text::Align::right, true, false, false});
  text::Table table(std::move(cols));
  for (const auto& r : t.rows) {
    std::vector<Cell> row;
    row.push_back(Cell::text(r.variant));
    row.push_back(Cell::integer(r.N));
    row.push_back(Cell::integer(r.n_particles));
    row.push_back(r.grid > 0 ? Cell::math(std::to_string(r.grid) + "^2") : Cell::number(NAN, "%g"));
    row.push_back(Cell::integer(r.M));
    for (double T : t.times) {
      const WorkPrecisionAt* a = at_time(r, T);
      row.push_back(a ? Cell::integer(a->steps) : Cell::text(""));
      row.push_back(Cell::number(a ? a->circulation_error : NAN, "%.3e"));
      row.push_back(Cell::sci(a ? std::abs(a->circulation_error) : NAN));
      row.push_back(Cell::sci(a ? a->energy_error : NAN));
      row.push_back(Cell::number(a ? a->cost_seconds : NAN, "%.3g"));
    }
    row.push_back(Cell::number(r.seconds_per_step * 1e3, "%.4g"));
    row.push_back(Cell::number(r.seconds_per_step, "%g"));
    row.push_back(Cell::number(r.ns_per_point_step, "%.1f"));
    row.push_back(Cell::text(text::number_or_dash("%.3g", r.timing_wall_seconds) + " (" +
                             std::to_string(r.timing_steps) + " steps)"));
    row.push_back(Cell::integer(r.timing_steps));
    row.push_back(Cell::number(r.timing_wall_seconds, "%g"));
    row.push_back(Cell::integer(r.study_tracers));
    row.push_back(Cell::number(r.study_seconds_per_step, "%g"));
    table.add_row(std::move(row));
  }
  return table;
}

}  // namespace

std::string work_precision_markdown_rows(const WorkPrecisionTable& t) { return work_precision_table(t).markdown(); }

std::string format_work_precision_markdown(const WorkPrecisionTable& t) {
  std::string out = "# " + t.title + "\n\n## Provenance\n\n";
  out += text::markdown_bullets(t.provenance);
  out += "\n";
  for (const auto& n : t.notes) out += n + "\n\n";
  out +=
      "Columns: N particles per side (N^2 particles), the HPM grid, M tracers on the loop; per output time T "
      "[revolutions] |e_M| = |C_M(T) - C_M(0)| / |C_M(0)|, the energy error max |H - H(0)| / available energy "
      "over [0, T] (the same for every M: tracers do not move the particles) and the cost to reach T; then the "
      "measured cost per step, per point (particle or tracer) and step, and the timing run it comes from.\n\n";
  out += work_precision_markdown_rows(t);
  const std::string reading = reading_paragraph(t);
  if (!reading.empty()) out += "\n" + reading + "\n";
  return out;
}

std::string format_work_precision_csv(const WorkPrecisionTable& t) {
  std::string out = text::comment_lines("# ", t.provenance);
  for (const auto& n : t.notes) out += "# note: " + text::one_line(n) + "\n";
  return out + work_precision_table(t).csv();
}

std::string format_work_precision_latex(const WorkPrecisionTable& t) {
  std::string out = "% " + text::one_line(t.title) +
                    "\n% Generated by kelvin study (work-precision table); do not edit. Needs "
                    "\\usepackage{booktabs}.\n";
  out += text::comment_lines("% ", t.provenance);
  for (const auto& n : t.notes) out += "% note: " + text::one_line(n) + "\n";
  out += "\n" + work_precision_table(t).latex_float(
                    text::tex_escape(t.title) + ". Cost: wall seconds of a run with $N^2$ particles and $M$ tracers, " +
                    std::to_string(t.threads) + " thread(s), shared machine.");
  return out;
}

nlohmann::ordered_json to_json(const WorkPrecisionTable& t) {
  using Json = nlohmann::ordered_json;
  auto n = [](double x) { return number_or_null<Json>(x); };
  Json j = Json::object();
  j["kelvin_work_precision"] = 1;
  j["title"] = t.title;
  Json prov = Json::object();
  for (const auto& [k, v] : t.provenance) prov[k] = v;
  j["provenance"] = prov;
  j["notes"] = t.notes;
  j["reading"] = reading_paragraph(t);
  j["timing_revolutions"] = t.timing_revolutions;
  j["threads"] = t.threads;
  j["times"] = t.times;
  Json rows = Json::array();
  for (const auto& r : t.rows) {
    Json jr = Json::object();
    jr["variant"] = r.variant;
    jr["N"] = r.N;
    jr["n_particles"] = r.n_particles;
    jr["grid"] = r.grid;
    jr["M"] = r.M;
    jr["timing_steps"] = r.timing_steps;
    jr["timing_wall_seconds"] = n(r.timing_wall_seconds);
    jr["seconds_per_step"] = n(r.seconds_per_step);
    jr["ns_per_point_step"] = n(r.ns_per_point_step);
    jr["study_tracers"] = r.study_tracers;
    jr["study_seconds_per_step"] = n(r.study_seconds_per_step);
    Json at = Json::array();
    for (const auto& a : r.at)
      at.push_back(Json{{"t_revolutions", a.t_revolutions},
                        {"steps", a.steps},
                        {"circulation_error", n(a.circulation_error)},
                        {"energy_error", n(a.energy_error)},
                        {"cost_seconds", n(a.cost_seconds)}});
    jr["at"] = at;
    rows.push_back(jr);
  }
  j["rows"] = rows;
  return j;
}

std::string format_work_precision_json(const WorkPrecisionTable& t) { return to_json(t).dump(2) + "\n"; }

WorkPrecisionTable work_precision_from_json(const nlohmann::json& j) {
  if (!j.is_object() || j.value("kelvin_work_precision", 0) != 1)
    throw std::runtime_error("not a kelvin work-precision table");
  auto n = [](const nlohmann::json& x) { return x.is_null() ? NAN : x.get<double>(); };
  WorkPrecisionTable t;
  t.title = j.at("title").get<std::string>();
  for (auto it = j.at("provenance").begin(); it != j.at("provenance").end(); ++it)
    t.provenance.emplace_back(it.key(), it.value().get<std::string>());
  t.notes = j.at("notes").get<std::vector<std::string>>();
  t.timing_revolutions = j.at("timing_revolutions").get<double>();
  t.threads = j.at("threads").get<int>();
  t.times = j.at("times").get<std::vector<double>>();
  for (const auto& jr : j.at("rows")) {
    WorkPrecisionRow r;
    r.variant = jr.at("variant").get<std::string>();
    r.N = jr.at("N").get<long>();
    r.n_particles = jr.at("n_particles").get<std::size_t>();
    r.grid = jr.at("grid").get<long>();
    r.M = jr.at("M").get<std::size_t>();
    r.timing_steps = jr.at("timing_steps").get<long>();
    r.timing_wall_seconds = n(jr.at("timing_wall_seconds"));
    r.seconds_per_step = n(jr.at("seconds_per_step"));
    r.ns_per_point_step = n(jr.at("ns_per_point_step"));
    r.study_tracers = jr.at("study_tracers").get<std::size_t>();
    r.study_seconds_per_step = n(jr.at("study_seconds_per_step"));
    for (const auto& ja : jr.at("at"))
      r.at.push_back({ja.at("t_revolutions").get<double>(), ja.at("steps").get<long>(), n(ja.at("circulation_error")),
                      n(ja.at("energy_error")), n(ja.at("cost_seconds"))});
    t.rows.push_back(std::move(r));
  }
  return t;
}

std::string format_work_precision_plot(const WorkPrecisionTable& t) {
  std::string out;
  out += text::comment_lines("# ", t.provenance);
  out += "# times";
  for (double T : t.times) out += " " + g17(T);
  out += "\n";
  // Blocks per (variant, N), in row order.
  std::string key;
  int block = -1;
  for (const auto& r : t.rows) {
    const std::string k = r.variant + "|" + std::to_string(r.N);
    if (k != key) {
      key = k;
      ++block;
      if (block > 0) out += "\n\n";
      out += "# index " + std::to_string(block) + ": N " + std::to_string(r.N) + " \"" + r.variant + "\"\n";
      out += "# M n_particles";
      for (double T : t.times) out += " cost_T" + t_text(T) + " abs_error_T" + t_text(T);
      out += "\n";
    }
    out += std::to_string(r.M) + " " + std::to_string(r.n_particles);
    for (double T : t.times) {
      const WorkPrecisionAt* a = at_time(r, T);
      out += " " + (a && std::isfinite(a->cost_seconds) ? g17(a->cost_seconds) : std::string("nan")) + " " +
             (a && std::isfinite(a->circulation_error) ? g17(std::abs(a->circulation_error)) : std::string("nan"));
    }
    out += "\n";
  }
  return out;
}

}  // namespace kelvin::study
