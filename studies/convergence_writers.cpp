// Writers of the convergence table: CSV (errors, fits), Markdown, LaTeX (booktabs), JSON.
// Conventions in convergence_writers.hpp.
#include "studies/convergence_writers.hpp"

#include "io/text.hpp"

#include <cmath>
#include <cstdio>
#include <string_view>
#include <vector>

namespace kelvin::study {
namespace {

// Numbers, escaping and tables: one rule for every writer (io/text.hpp).
std::string num(const char* fmt, double x) __attribute__((format(printf, 1, 0)));
std::string num(const char* fmt, double x) { return text::number(fmt, x); }
std::string g17(double x) { return text::exact(x); }
using text::Align;
using text::Cell;
using text::Column;
using text::kDash;
using text::kTexDash;
using text::one_line;
using text::tex_escape;
using text::tex_sci;

bool has_variants(const std::vector<SeriesAnalysis>& all) {
  for (const SeriesAnalysis& a : all)
    if (!a.series.variant.empty()) return true;
  return false;
}

// Annotation names of a series, first-seen order over its points.
std::vector<std::string> annotation_names(const SeriesAnalysis& a) {
  std::vector<std::string> names;
  for (const AnalyzedPoint& p : a.points)
    for (const auto& kv : p.annotations) {
      bool seen = false;
      for (const std::string& n : names) seen = seen || n == kv.first;
      if (!seen) names.push_back(kv.first);
    }
  return names;
}

const double* annotation(const AnalyzedPoint& p, const std::string& name) {
  for (const auto& kv : p.annotations)
    if (kv.first == name) return &kv.second;
  return nullptr;
}

bool asymptotic(const Fit& f) { return f.status == FitStatus::asymptotic; }

// The limit test in words: "e_inf = -2.0e-12 +- 2.9e-11 (b 2.4e-12): consistent with 0", "—".
std::string limit_text(const SeriesAnalysis& a) {
  if (!a.series.zero_limit) return "";
  const Extrapolation& x = a.limit;
  if (x.status == LimitStatus::not_tested) return "not tested (" + x.note + ")";
  return "e_inf = " + num("%.2e", x.e_inf) + " \xC2\xB1 " + num("%.2e", x.u) + " (b " + num("%.1e", x.round_off) +
         "): " + std::string(to_string(x.status));
}

// The fit in one phrase when it has no order: "floor 4.066e-03 from N = 64", the status.
std::string status_text(const Fit& f) {
  if (f.status == FitStatus::floor) return "floor " + num("%.4g", f.floor_value) + " from " + num("%g", f.floor_level);
  if (f.status == FitStatus::round_off)
    return "at round-off from " + num("%g", f.floor_level) + " (|e| " + num("%.2g", f.floor_value) + ")";
  if (f.status == FitStatus::exponential)
    return "exponential: rate " + num("%.3g", f.rate) + " [" + num("%.3g", f.rate_ci_low) + ", " +
           num("%.3g", f.rate_ci_high) + "] per unit" +
           (std::isfinite(f.floor_level) ? ", at round-off from " + num("%g", f.floor_level) : std::string());
  return std::string(to_string(f.status));
}

// ---- Markdown ------------------------------------------------------------------------------

std::string expected_text(const Series& s) {
  if (std::isnan(s.p_expected)) return kDash;
  return num("%g", s.p_expected) + " \xC2\xB1 " + num("%g", s.p_tolerance);
}

std::string within_text(const SeriesAnalysis& a) {
  if (std::isnan(a.series.p_expected) || a.judgement.empty()) return kDash;
  return a.judgement;
}

std::string series_heading(const Series& s) {
  std::string h = s.quantity;
  if (!s.variant.empty()) h += " (variant " + s.variant + ")";
  h += " \xE2\x80\x94 axis " + s.axis + ", ";
  h += std::isnan(s.t_revolutions) ? "whole run" : "T = " + num("%g", s.t_revolutions) + " revolutions";
  return h + " (" + h_rule(s.axis) + ")";
}

// T [rev] of a series: its number, or "whole run" (NaN) in Markdown and LaTeX.
Cell time_cell(double t_revolutions) {
  if (!std::isnan(t_revolutions)) return Cell::number(t_revolutions, "%g");
  return Cell::per_format(Cell::text("whole run"), Cell::number(NAN, "%g"), Cell::text("whole run"));
}

// The one table of the fits, a row per series: fits.csv (with its CSV-only columns: the CI
// bounds, the status word, the floor, limit and rate numbers), and the summary tables of
// convergence.md and convergence.tex. A fit that is not asymptotic shows no order, stderr, CI
// or R^2: empty CSV fields, "—" in Markdown, its status across those four columns in LaTeX.
text::Table fits_table(const std::vector<SeriesAnalysis>& all) {
  const bool variants = has_variants(all);
  auto csv = [](const char* name) { return Column{name, "", "", Align::right, true, false, false}; };
  auto md = [](const char* name) { return Column{name, "", "", Align::left, false, true, false}; };
  std::vector<Column> cols = {csv("quantity"), {"quantity", "quantity", "Quantity", Align::left, false, true, true}};
  if (variants) cols.push_back({"variant", "variant", "Variant", Align::left, false, true, true});
  for (Column c : std::initializer_list<Column>{{"axis", "axis", "Axis", Align::left},
                                                {"t_revolutions", "T [rev]", "$T$ [rev]"},
                                                {"order", "order", "Order"},
                                                {"stderr", "stderr", "Std.\\ error"},
                                                csv("ci_low"),
                                                csv("ci_high"),
                                                {"ci", "95% CI", "95\\% CI", Align::center, false, true, true},
                                                {"r2", "R\xC2\xB2", "$R^2$"},
                                                {"n_used", "used", "Used"},
                                                {"n_dropped", "dropped", "Dropped"},
                                                csv("status"),
                                                csv("judgement"),
                                                md("status"),
                                                {"expected", "expected", "Expected", Align::left, false, true, true},
                                                md("within")})
    cols.push_back(std::move(c));
  for (const char* name : {"floor_value", "floor_level", "e_inf", "e_inf_u", "e_inf_roundoff", "e_inf_bound", "e_inf_p",
                           "e_inf_fitted", "limit", "rate", "rate_ci_low", "rate_ci_high"})
    cols.push_back(csv(name));
  cols.push_back({"e_inf", "e_inf", "$e_\\infty$", Align::left, false, true, true});
  text::Table t(std::move(cols));
  for (const SeriesAnalysis& a : all) {
    const Series& s = a.series;
    const Fit& f = a.fit;
    const Extrapolation& x = a.limit;
    const bool ok = asymptotic(f);
    auto shown = [ok](double v) { return ok ? v : NAN; };
    std::vector<Cell> row = {Cell::text(quantity_label(s)), Cell::text(s.quantity)};
    if (variants) row.push_back(Cell::text(s.variant));
    row.push_back(Cell::text(s.axis));
    row.push_back(time_cell(s.t_revolutions));
    if (ok)
      row.push_back(Cell::number(f.order, "%.3f"));
    else
      row.push_back(Cell::per_format(Cell::number(NAN, "%.3f"), Cell::number(NAN, "%.3f"), Cell::text(status_text(f)))
                        .spanning(4, Align::center));
    row.push_back(Cell::number(shown(f.std_error), "%.2g"));
    row.push_back(Cell::number(shown(f.ci_low), "%.3f"));
    row.push_back(Cell::number(shown(f.ci_high), "%.3f"));
    row.push_back(ok ? Cell::math("[" + num("%.3f", f.ci_low) + ", " + num("%.3f", f.ci_high) + "]")
                     : Cell::text(kDash));
    row.push_back(Cell::number(shown(f.r2), "%.6f"));
    row.push_back(Cell::text(std::to_string(f.n_used)));
    row.push_back(Cell::text(std::to_string(f.n_dropped)));
    row.push_back(Cell::text(std::string(to_string(f.status))));
    row.push_back(Cell::text(a.judgement));
    row.push_back(Cell::text(status_text(f)));
    const std::string tex_expected = std::isnan(s.p_expected)
                                         ? std::string(kTexDash)
                                         : "$" + num("%g", s.p_expected) + " \\pm " + num("%g", s.p_tolerance) + "$ (" +
                                               tex_escape(a.judgement) + ")";
    row.push_back(Cell::per_format(Cell::text(expected_text(s)), Cell::text(""), Cell::verbatim(tex_expected)));
    row.push_back(Cell::text(within_text(a)));
    for (double v : {f.floor_value, f.floor_level, x.e_inf, x.u, x.round_off, x.bound, x.p, x.e_inf_fitted})
      row.push_back(Cell::number(v, "%g"));
    row.push_back(Cell::text(s.zero_limit ? std::string(to_string(x.status)) : std::string()));
    for (double v : {f.rate, f.rate_ci_low, f.rate_ci_high}) row.push_back(Cell::number(v, "%g"));
    const std::string lim = limit_text(a);
    std::string tex_lim = kTexDash;
    if (s.zero_limit)
      tex_lim = x.status == LimitStatus::not_tested
                    ? std::string("not tested")
                    : tex_sci(x.e_inf) + " $\\pm$ " + tex_sci(x.u) + " (" + std::string(to_string(x.status)) + ")";
    row.push_back(
        Cell::per_format(Cell::text(lim.empty() ? std::string(kDash) : lim), Cell::text(""), Cell::verbatim(tex_lim)));
    t.add_row(std::move(row));
  }
  return t;
}

// The table of one series' points: value, h, error, local order to the next point, the
// annotations, "dropped: reason"; in LaTeX the fit is its closing line.
text::Table points_table(const SeriesAnalysis& a) {
  const std::vector<std::string> names = annotation_names(a);
  std::vector<Column> cols = {{a.series.axis, a.series.axis, ""},
                              {"h", "h", "$h$"},
                              {"error", "error", "Error"},
                              {"local_order", "local order", "Local order"}};
  for (const std::string& n : names) cols.push_back({n, n, ""});
  cols.push_back({"note", "note", "Note", Align::left, true, true, true, "p{5cm}"});
  text::Table t(std::move(cols));
  for (const AnalyzedPoint& p : a.points) {
    std::vector<Cell> row = {Cell::number(p.value, "%g"), Cell::number(p.h, "%.4g"), Cell::sci(p.error, "%.3e"),
                             Cell::number(p.local_order, "%.3f")};
    for (const std::string& n : names) {
      const double* v = annotation(p, n);
      row.push_back(v ? Cell::number(*v, "%.4g") : Cell::text(""));
    }
    row.push_back(Cell::text(p.used ? std::string() : "dropped: " + p.drop_reason));
    t.add_row(std::move(row));
  }
  const Fit& f = a.fit;
  std::string fit_line;
  if (asymptotic(f))
    fit_line = "Order $" + num("%.3f", f.order) + " \\pm " + num("%.2g", f.std_error) + "$, 95\\% CI $[" +
               num("%.3f", f.ci_low) + ", " + num("%.3f", f.ci_high) + "]$, $R^2 = " + num("%.6f", f.r2) + "$";
  else
    fit_line = tex_escape(status_text(f)) + (f.note.empty() ? std::string() : " (" + tex_escape(f.note) + ")");
  fit_line += "; " + std::to_string(f.n_used) + " used, " + std::to_string(f.n_dropped) + " dropped";
  t.set_latex_footer(Cell::verbatim(fit_line));
  return t;
}

}  // namespace

// ---- CSV -----------------------------------------------------------------------------------

std::string format_errors_csv(const ConvergenceTable& table) {
  // value and error as exact text, a non-finite one spelled out ("nan", "inf").
  text::Table t({{"quantity"}, {"axis"}, {"value"}, {"t_revolutions"}, {"error"}});
  for (const SeriesAnalysis& a : table.analyze())
    for (const AnalyzedPoint& p : a.points)
      t.add_row({Cell::text(quantity_label(a.series)), Cell::text(a.series.axis), Cell::verbatim(g17(p.value)),
                 Cell::number(a.series.t_revolutions, "%g"), Cell::verbatim(g17(p.error))});
  return text::comment_lines("# ", table.provenance()) + t.csv();
}

std::string format_fits_csv(const ConvergenceTable& table) {
  return text::comment_lines("# ", table.provenance()) + fits_table(table.analyze()).csv();
}

// ---- Markdown ------------------------------------------------------------------------------

std::string format_markdown(const ConvergenceTable& table) {
  const std::vector<SeriesAnalysis> all = table.analyze();
  std::string out = "# " + text::markdown_cell(table.title().empty() ? "Convergence table" : table.title()) + "\n\n";

  out += "## Provenance\n\n";
  if (table.provenance().empty()) out += "(none recorded)\n";
  out += text::markdown_bullets(table.provenance());
  out += "\n";
  for (const std::string& n : table.notes()) out += n + "\n\n";

  out += "## Fitted orders\n\n";
  out +=
      "Least squares of log|e| on log h over the points in the asymptotic window; "
      "95% CI from Student t with n - 2 degrees of freedom. "
      "A fit with fewer than 3 points left, or whose local orders do not settle, is "
      "`not asymptotic` and has no number; one that settles at a non-zero value is a `floor` "
      "(its value and the level from which it holds); a fit of 3 points (1 degree of freedom) is "
      "not judged against the expected order. e_inf: the h -> 0 limit of the signed error by "
      "Richardson extrapolation with the expected order from the finest two levels, \xC2\xB1 u "
      "(its change with one level less), b its round-off bound; `defect` when |e_inf| > k u + b "
      "(convergence.hpp).\n\n";
  out += fits_table(all).markdown();
  out += "\n";

  for (const SeriesAnalysis& a : all) {
    const Series& s = a.series;
    const Fit& f = a.fit;
    out += "## " + text::markdown_cell(series_heading(s)) + "\n\n";
    out += points_table(a).markdown();
    out += "\n**Fit**: ";
    if (asymptotic(f))
      out += "order " + num("%.3f", f.order) + " \xC2\xB1 " + num("%.2g", f.std_error) + ", 95% CI [" +
             num("%.3f", f.ci_low) + ", " + num("%.3f", f.ci_high) + "], R\xC2\xB2 = " + num("%.6f", f.r2) + ", ";
    out += std::to_string(f.n_used) + " used / " + std::to_string(f.n_dropped) + " dropped, status **" +
           text::markdown_cell(status_text(f)) + "**";
    if (!f.note.empty()) out += " (" + text::markdown_cell(f.note) + ")";
    out += ". Expected order: " + expected_text(s);
    if (!s.p_reason.empty()) out += " (" + text::markdown_cell(s.p_reason) + ")";
    if (!std::isnan(s.p_expected)) {
      if (!asymptotic(f))
        out += ", no asymptotic fit to compare";
      else if (a.judgement.rfind("not judged", 0) == 0)
        out += ", " + text::markdown_cell(a.judgement);
      else
        out += a.within_expected ? ", 95% CI within it" : ", 95% CI NOT within it";
    }
    out += ".\n\n";
    if (s.zero_limit) {
      const Extrapolation& x = a.limit;
      out += "**Limit** (h \xE2\x86\x92 0): ";
      if (x.status == LimitStatus::not_tested)
        out += "not tested (" + text::markdown_cell(x.note) + ").\n\n";
      else
        out += "e_inf = " + num("%.3e", x.e_inf) + " (next pair " + num("%.3e", x.e_inf_next) +
               "), u = " + num("%.2e", x.u) + ", b = " + num("%.2e", x.round_off) +
               ", k u + b = " + num("%.2e", x.bound) + " with order " + num("%g", x.p) + " (" + x.p_source +
               "); with the fitted order: " + text::number_or_dash("%.3e", x.e_inf_fitted) + ". **" +
               std::string(to_string(x.status)) + "**.\n\n";
    }
  }
  return out;
}

// ---- LaTeX ---------------------------------------------------------------------------------

std::string format_latex(const ConvergenceTable& table) {
  const std::vector<SeriesAnalysis> all = table.analyze();
  const std::string title = table.title().empty() ? "Convergence table" : table.title();
  std::string out = "% " + one_line(title) + "\n";
  out += "% Generated from the convergence table (kelvin); do not edit. Needs \\usepackage{booktabs}.\n";
  out += text::comment_lines("% ", table.provenance());
  for (const std::string& n : table.notes()) out += "% note: " + one_line(n) + "\n";
  out += "\n";

  // Summary of fits, then one table of points per series.
  out += fits_table(all).latex_float(tex_escape(title) +
                                     ": fitted orders (least squares on log-log axes, 95\\% CI from Student $t$)") +
         "\n";
  for (const SeriesAnalysis& a : all) {
    const Series& s = a.series;
    std::string caption = s.quantity;
    if (!s.variant.empty()) caption += " (" + s.variant + ")";
    caption += ", axis " + s.axis + ", " +
               (std::isnan(s.t_revolutions) ? std::string("whole run")
                                            : "T = " + num("%g", s.t_revolutions) + " revolutions") +
               ", " + h_rule(s.axis);
    out += points_table(a).latex_float(tex_escape(caption)) + "\n";
  }
  return out;
}

// ---- JSON ----------------------------------------------------------------------------------

nlohmann::ordered_json to_json(const ConvergenceTable& table) {
  using Json = nlohmann::ordered_json;
  Json j = Json::object();
  j["title"] = table.title();
  Json prov = Json::object();
  for (const auto& [k, v] : table.provenance()) prov[k] = v;
  j["provenance"] = prov;
  j["notes"] = table.notes();
  Json series = Json::array();
  for (const SeriesAnalysis& a : table.analyze()) {
    const Series& s = a.series;
    const Fit& f = a.fit;
    const bool ok = asymptotic(f);
    Json js = Json::object();
    js["quantity"] = s.quantity;
    js["variant"] = s.variant;
    js["axis"] = s.axis;
    js["h_rule"] = h_rule(s.axis);
    js["t_revolutions"] = number_or_null(s.t_revolutions);
    js["p_expected"] = number_or_null(s.p_expected);
    js["p_tolerance"] = number_or_null(s.p_tolerance);
    js["window_tolerance"] = s.window_tolerance;
    js["round_off_floor"] = s.round_off_floor;
    js["p_reason"] = s.p_reason;
    js["zero_limit"] = s.zero_limit;
    Json points = Json::array();
    Json dropped = Json::array();
    for (const AnalyzedPoint& p : a.points) {
      Json jp = Json::object();
      jp["value"] = p.value;
      jp["h"] = p.h;
      jp["error"] = number_or_null(p.error);
      if (!std::isfinite(p.error)) jp["error_text"] = num("%g", p.error);
      jp["local_order"] = number_or_null(p.local_order);
      jp["used"] = p.used;
      jp["drop_reason"] = p.used ? Json(nullptr) : Json(p.drop_reason);
      jp["round_off"] = number_or_null(p.round_off);
      Json ann = Json::object();
      for (const auto& [k, v] : p.annotations) ann[k] = number_or_null(v);
      jp["annotations"] = ann;
      points.push_back(jp);
      if (!p.used) dropped.push_back(Json{{"value", p.value}, {"reason", p.drop_reason}});
    }
    js["points"] = points;
    js["dropped"] = dropped;
    Json jf = Json::object();
    jf["status"] = std::string(to_string(f.status));
    jf["note"] = f.note;
    auto field = [ok](double x) { return ok ? number_or_null(x) : Json(nullptr); };
    jf["order"] = field(f.order);
    jf["stderr"] = field(f.std_error);
    jf["ci_low"] = field(f.ci_low);
    jf["ci_high"] = field(f.ci_high);
    jf["r2"] = field(f.r2);
    jf["log_constant"] = field(f.log_constant);
    jf["n_used"] = f.n_used;
    jf["n_dropped"] = f.n_dropped;
    jf["within_expected"] = std::isnan(s.p_expected) ? Json(nullptr) : Json(a.within_expected);
    jf["judgement"] = a.judgement;
    jf["floor_value"] = number_or_null(f.floor_value);
    jf["floor_level"] = number_or_null(f.floor_level);
    jf["model"] = s.model == ConvergenceModel::exponential ? "exponential" : "power";
    jf["rate"] = number_or_null(f.rate);
    jf["rate_ci_low"] = number_or_null(f.rate_ci_low);
    jf["rate_ci_high"] = number_or_null(f.rate_ci_high);
    js["fit"] = jf;
    if (s.zero_limit) {
      const Extrapolation& x = a.limit;
      js["limit"] = Json{{"status", std::string(to_string(x.status))},
                         {"e_inf", number_or_null(x.e_inf)},
                         {"e_inf_next", number_or_null(x.e_inf_next)},
                         {"u", number_or_null(x.u)},
                         {"u_truncation", number_or_null(x.u_truncation)},
                         {"u_order", number_or_null(x.u_order)},
                         {"round_off", number_or_null(x.round_off)},
                         {"k", number_or_null(x.k)},
                         {"bound", number_or_null(x.bound)},
                         {"p", number_or_null(x.p)},
                         {"p_source", x.p_source},
                         {"e_inf_fitted", number_or_null(x.e_inf_fitted)},
                         {"note", x.note}};
    } else {
      js["limit"] = nullptr;
    }
    series.push_back(js);
  }
  j["series"] = series;
  return j;
}

std::string format_json(const ConvergenceTable& table) { return to_json(table).dump(2) + "\n"; }

}  // namespace kelvin::study

namespace kelvin::study {

namespace {
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) out += c == '"' ? '\'' : c;
  return out + "\"";
}
}  // namespace

std::string format_plot_data(const ConvergenceTable& table) {
  std::string out = text::comment_lines("# ", table.provenance());
  const auto an = table.analyze();
  for (std::size_t i = 0; i < an.size(); ++i) {
    const SeriesAnalysis& a = an[i];
    if (i > 0) out += "\n\n";
    out += "# index " + std::to_string(i) + ": " + quantity_label(a.series) + " axis " + a.series.axis +
           " T = " + g17(a.series.t_revolutions) + " revolutions; order " + g17(a.fit.order) + " (" +
           std::string(to_string(a.fit.status)) + ")\n";
    for (const AnalyzedPoint& p : a.points)
      if (!p.excluded.empty()) out += "# excluded " + g17(p.value) + ": " + p.excluded + "\n";
    out += "# value h error abs_error used local_order excluded\n";
    for (const AnalyzedPoint& p : a.points)
      out += g17(p.value) + " " + g17(p.h) + " " + g17(p.error) + " " + g17(std::abs(p.error)) + " " +
             (p.used ? "1" : "0") + " " + g17(p.local_order) + " " + (p.excluded.empty() ? "0" : "1") + "\n";
  }
  return out;
}

std::string format_plot_index(const ConvergenceTable& table) {
  std::string out = text::comment_lines("# ", table.provenance());
  out += "# index quantity axis t_revolutions variant order log_constant status\n";
  const auto an = table.analyze();
  for (std::size_t i = 0; i < an.size(); ++i) {
    const SeriesAnalysis& a = an[i];
    out += std::to_string(i) + " " + a.series.quantity + " " + a.series.axis + " " + g17(a.series.t_revolutions) + " " +
           quoted(a.series.variant) + " " + g17(a.fit.order) + " " + g17(a.fit.log_constant) + " " +
           (a.fit.status == FitStatus::asymptotic    ? "asymptotic"
            : a.fit.status == FitStatus::floor       ? "floor"
            : a.fit.status == FitStatus::excluded    ? "excluded"
            : a.fit.status == FitStatus::exponential ? "exponential"
            : a.fit.status == FitStatus::round_off   ? "round_off"
                                                     : "not_asymptotic") +
           "\n";
  }
  return out;
}

}  // namespace kelvin::study
