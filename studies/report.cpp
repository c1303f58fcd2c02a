// `kelvin report`: reports/README.md from the study folders. See report.hpp.
#include "studies/report.hpp"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <iostream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "io/atomic_file.hpp"
#include "io/text.hpp"
#include "studies/work_precision.hpp"

namespace kelvin::study {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + p.string());
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string fmt(const char* f, double x) { return text::number(f, x); }
using text::Align;
using text::Cell;
using text::Column;

// A JSON number, or NaN for null / absent.
double number(const json& j, const char* key) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_number()) return NAN;
  return j[key].get<double>();
}
std::string text(const json& j, const char* key) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_string()) return "";
  return j[key].get<std::string>();
}

std::string trev_text(double T) {
  if (std::isnan(T)) return "the whole run";
  return "T = " + fmt("%g", T) + (T == 1 ? " revolution" : " revolutions");
}

// Rows of a CSV file after its '#' lines: the header, then the records (RFC 4180 quoting).
std::vector<std::vector<std::string>> read_csv(const fs::path& p) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(read_text(p));
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> f(1);
    bool quoted = false;
    for (std::size_t i = 0; i < line.size(); ++i) {
      const char c = line[i];
      if (quoted) {
        if (c == '"' && i + 1 < line.size() && line[i + 1] == '"')
          f.back() += '"', ++i;
        else if (c == '"')
          quoted = false;
        else
          f.back() += c;
      } else if (c == '"')
        quoted = true;
      else if (c == ',')
        f.emplace_back();
      else
        f.back() += c;
    }
    rows.push_back(std::move(f));
  }
  return rows;
}

// One study folder, as read.
struct Figure {
  std::string file, caption;
};
struct Study {
  std::string name;                             // folder name
  json conv;                                    // convergence.json
  json gate;                                    // gate.json, or null
  std::vector<std::vector<std::string>> cases;  // cases.csv (header first), or empty
  std::vector<Figure> figures;
  std::string figures_time;                          // figures.txt, or empty
  std::string report_md;                             // report.md, or empty
  std::optional<WorkPrecisionTable> work_precision;  // work_precision.json, when present
  std::vector<std::string> files;                    // the study's files, for links
  double compute_seconds = NAN;
};

const std::vector<std::string>& preferred_order() {
  static const std::vector<std::string> o = {"circulation", "energy", "schemes", "controls"};
  return o;
}

Study read_study(const fs::path& dir, std::vector<std::string>* notes) {
  Study s;
  s.name = dir.filename().string();
  try {
    s.conv = json::parse(read_text(dir / "convergence.json"));
  } catch (const json::exception& e) {
    throw std::runtime_error((dir / "convergence.json").string() + ": " + e.what());
  }
  if (fs::is_regular_file(dir / "gate.json")) {
    try {
      s.gate = json::parse(read_text(dir / "gate.json"));
    } catch (const json::exception& e) { throw std::runtime_error((dir / "gate.json").string() + ": " + e.what()); }
    // A gate belongs to the study whose hash it carries: one of another study written into the
    // same folder (or left by an earlier version of this study) is not shown as this one's.
    const std::string conv_hash = s.conv.contains("provenance") && s.conv["provenance"].is_object()
                                      ? s.conv["provenance"].value("study_hash", "")
                                      : "";
    const std::string gate_hash = s.gate.is_object() ? s.gate.value("study_hash", "") : "";
    if (!gate_hash.empty() && gate_hash != conv_hash) {
      if (notes)
        notes->push_back(s.name + "/gate.json: written by another study (study hash " + gate_hash +
                         ", convergence.json's " + (conv_hash.empty() ? std::string("none") : conv_hash) +
                         "); not shown");
      s.gate = json();
    } else if (gate_hash.empty() && notes) {
      notes->push_back(s.name +
                       "/gate.json: carries no study hash (written before gates named their study); "
                       "attributed by its folder");
    }
  }
  if (fs::is_regular_file(dir / "cases.csv")) {
    s.cases = read_csv(dir / "cases.csv");
    if (!s.cases.empty()) {
      const auto& h = s.cases.front();
      const auto it = std::find(h.begin(), h.end(), "wall_seconds");
      if (it != h.end()) {
        const std::size_t c = static_cast<std::size_t>(it - h.begin());
        double sum = 0;
        for (std::size_t r = 1; r < s.cases.size(); ++r)
          if (c < s.cases[r].size()) sum += std::atof(s.cases[r][c].c_str());
        s.compute_seconds = sum;
      }
    }
  } else if (notes) {
    notes->push_back(s.name + ": no cases.csv");
  }
  std::vector<std::string> pngs;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    const std::string n = e.path().filename().string();
    if (n.empty() || n[0] == '.') continue;  // temporaries
    if (e.path().extension() == ".png") pngs.push_back(n);
    s.files.push_back(n);
  }
  std::sort(pngs.begin(), pngs.end());
  std::sort(s.files.begin(), s.files.end());
  for (const auto& p : pngs) {
    Figure f{p, ""};
    const fs::path cap = dir / (fs::path(p).stem().string() + ".txt");
    if (fs::is_regular_file(cap)) {
      f.caption = read_text(cap);
      while (!f.caption.empty() && (f.caption.back() == '\n' || f.caption.back() == '\r')) f.caption.pop_back();
    } else if (notes) {
      notes->push_back(s.name + "/" + p + ": no caption file " + cap.filename().string());
    }
    s.figures.push_back(std::move(f));
  }
  if (fs::is_regular_file(dir / "figures.txt")) {
    s.figures_time = read_text(dir / "figures.txt");
    while (!s.figures_time.empty() && s.figures_time.back() == '\n') s.figures_time.pop_back();
  }
  if (s.figures.empty() && notes) notes->push_back(s.name + ": no figures (run studies/figures/make_figures.sh)");
  if (fs::is_regular_file(dir / "report.md")) s.report_md = read_text(dir / "report.md");
  if (fs::is_regular_file(dir / "work_precision.json")) {
    try {
      s.work_precision = work_precision_from_json(json::parse(read_text(dir / "work_precision.json")));
    } catch (const std::exception& e) {
      throw std::runtime_error((dir / "work_precision.json").string() + ": " + e.what());
    }
  }
  return s;
}

// "order 2.000 (95% CI [1.999, 2.000], 6 of 6 levels)" or "not asymptotic (...)".
std::string fit_phrase(const json& series) {
  const json& fit = series.contains("fit") ? series["fit"] : json();
  const std::string status = text(fit, "status");
  const double n_used = number(fit, "n_used"), n_dropped = number(fit, "n_dropped");
  std::string levels;
  if (!std::isnan(n_used) && !std::isnan(n_dropped))
    levels = fmt("%.0f", n_used) + " of " + fmt("%.0f", n_used + n_dropped) + " levels used";
  const double p = number(fit, "order");
  if (status != "asymptotic" || std::isnan(p)) {
    std::string why = text(fit, "note");
    return "not asymptotic" + std::string(why.empty() ? "" : " (" + why + ")");
  }
  return "order " + fmt("%.3f", p) + " (95% CI [" + fmt("%.3f", number(fit, "ci_low")) + ", " +
         fmt("%.3f", number(fit, "ci_high")) + "], " + levels + ")";
}

std::string expected_phrase(const json& series) {
  const double p = number(series, "p_expected"), tol = number(series, "p_tolerance");
  if (std::isnan(p)) return "";
  return fmt("%g", p) + (std::isnan(tol) ? "" : " ± " + fmt("%g", tol));
}

std::string series_name(const json& series) {
  const std::string v = text(series, "variant");
  return text(series, "quantity") + (v.empty() ? "" : " [" + v + "]") + " in " + text(series, "axis");
}

// The numbers paragraph: per (quantity, variant, axis) the fits at each output time.
std::string numbers_paragraph(const Study& s) {
  std::string out;
  const json& series = s.conv.contains("series") ? s.conv["series"] : json::array();
  std::vector<std::string> keys;
  std::map<std::string, std::vector<const json*>> by_key;
  for (const auto& sr : series) {
    const std::string k = series_name(sr);
    if (!by_key.count(k)) keys.push_back(k);
    by_key[k].push_back(&sr);
  }
  if (!keys.empty()) out += "Fitted orders (least squares over the asymptotic levels; `fits.csv`):\n\n";
  for (const auto& k : keys) {
    const auto& list = by_key[k];
    std::string line = "- " + k + ": ";
    int outside = 0;
    for (std::size_t i = 0; i < list.size(); ++i) {
      const json& sr = *list[i];
      line += (i > 0 ? "; " : "") + std::string("at ") + trev_text(number(sr, "t_revolutions")) + " " + fit_phrase(sr);
      const json& fit = sr.contains("fit") ? sr["fit"] : json();
      if (fit.contains("within_expected") && fit["within_expected"].is_boolean() &&
          !fit["within_expected"].get<bool>() && text(fit, "status") == "asymptotic")
        ++outside;
    }
    const std::string ex = expected_phrase(*list.front());
    if (!ex.empty()) {
      line += "; expected " + ex;
      if (outside > 0) line += fmt(" (the CI of %.0f fit", outside) + (outside > 1 ? "s" : "") + " reaches outside it)";
    }
    out += line + ".\n";
  }
  if (!s.gate.is_null()) {
    out += "\nGate (" + text(s.gate, "quantity") + " in " + text(s.gate, "axis") + " at " +
           trev_text(number(s.gate, "revolutions")) + "; an asymptotic fit whose 95% CI lies inside [" +
           fmt("%g", number(s.gate, "low")) + ", " + fmt("%g", number(s.gate, "high")) + "] passes): ";
    std::string v;
    if (s.gate.contains("verdicts"))
      for (const auto& g : s.gate["verdicts"]) {
        const std::string name = text(g, "variant").empty() ? s.name : text(g, "variant");
        const bool passed = g.value("passed", false), as_exp = g.value("as_expected", false);
        v += (v.empty() ? "" : "; ") + name + " " + (passed ? "passes" : "fails") + " (expected " + text(g, "expect") +
             (as_exp ? "" : ", NOT as expected") + ")";
      }
    out += v + ". " +
           (s.gate.value("ok", false) ? "Every verdict is as expected." : "**Not every verdict is as expected.**") +
           "\n";
  }
  return out;
}

std::string fits_table(const Study& s) {
  const json& series = s.conv.contains("series") ? s.conv["series"] : json::array();
  if (series.empty()) return "";
  text::Table t({{"quantity", "", "", Align::left},
                 {"variant", "", "", Align::left},
                 {"axis", "", "", Align::left},
                 {"T [rev]"},
                 {"order"},
                 {"95% CI", "", "", Align::center},
                 {"R²"},
                 {"used / dropped"},
                 {"status", "", "", Align::left},
                 {"expected", "", "", Align::left},
                 {"within", "", "", Align::left}});
  for (const auto& sr : series) {
    const json& fit = sr.contains("fit") ? sr["fit"] : json();
    const bool asym = text(fit, "status") == "asymptotic" && !std::isnan(number(fit, "order"));
    const double T = number(sr, "t_revolutions");
    std::string within = "—";
    if (asym && fit.contains("within_expected") && fit["within_expected"].is_boolean())
      within = fit["within_expected"].get<bool>() ? "yes" : "no";
    t.add_row(
        {Cell::text(text(sr, "quantity")), Cell::text(text(sr, "variant").empty() ? "—" : text(sr, "variant")),
         Cell::text(text(sr, "axis")), Cell::text(std::isnan(T) ? "whole run" : fmt("%g", T)),
         Cell::text(asym ? fmt("%.3f", number(fit, "order")) : "—"),
         Cell::text(asym ? "[" + fmt("%.3f", number(fit, "ci_low")) + ", " + fmt("%.3f", number(fit, "ci_high")) + "]"
                         : "—"),
         Cell::text(asym ? fmt("%.6f", number(fit, "r2")) : "—"),
         Cell::text(fmt("%.0f", number(fit, "n_used")) + " / " + fmt("%.0f", number(fit, "n_dropped"))),
         Cell::text(asym ? "asymptotic" : "not asymptotic"),
         Cell::text(expected_phrase(sr).empty() ? "—" : expected_phrase(sr)), Cell::text(within)});
  }
  return t.markdown();
}

std::string gate_table(const Study& s) {
  if (s.gate.is_null() || !s.gate.contains("verdicts")) return "";
  auto col = [](const char* name) { return Column{name, "", "", Align::none}; };
  text::Table t({col("variant"), col("fit"), col("gate"), col("expected"), col("verdict")});
  for (const auto& g : s.gate["verdicts"])
    t.add_row({Cell::text(text(g, "variant").empty() ? "—" : text(g, "variant")), Cell::text(text(g, "detail")),
               Cell::text(g.value("passed", false) ? "pass" : "fail"), Cell::text(text(g, "expect")),
               Cell::text(g.value("as_expected", false) ? "as expected" : "**NOT as expected**")});
  return t.markdown();
}

// The Cases table from cases.csv: the columns of `cols` that the file has, numbers shown in
// their format (a field that is not a number as it stands), an empty field as "—".
std::string cases_table(const Study& s) {
  if (s.cases.size() < 2) return "";
  const auto& h = s.cases.front();
  struct Col {
    const char* key;
    const char* title;
    const char* f;  // printf format for numbers, nullptr for text
  };
  const Col cols[] = {{"index", "#", nullptr},
                      {"label", "case", nullptr},
                      {"steps", "steps", nullptr},
                      {"wall_seconds", "wall [s]", "%.2f"},
                      {"ns_per_particle_step", "ns per point-step", "%.1f"},
                      {"max_energy_error", "max |dH|/avail", "%.3e"},
                      {"energy_drift_per_rev", "drift /rev", "%.2e"},
                      {"momentum_drift", "momentum drift", "%.2e"}};
  std::vector<std::pair<const Col*, std::size_t>> have;
  std::vector<Column> columns;
  for (const auto& c : cols) {
    const auto it = std::find(h.begin(), h.end(), c.key);
    if (it == h.end()) continue;
    have.emplace_back(&c, static_cast<std::size_t>(it - h.begin()));
    columns.push_back({c.title, "", "", c.f ? Align::right : Align::none});
  }
  if (have.empty()) return "";
  text::Table t(std::move(columns));
  for (std::size_t r = 1; r < s.cases.size(); ++r) {
    std::vector<Cell> row;
    for (const auto& [c, i] : have) {
      const std::string v = i < s.cases[r].size() ? s.cases[r][i] : "";
      std::string shown = v;
      if (c->f && !v.empty()) {
        char* end = nullptr;
        const double x = std::strtod(v.c_str(), &end);
        if (end && *end == '\0') shown = fmt(c->f, x);
      }
      row.push_back(Cell::text(shown.empty() ? "—" : shown));
    }
    t.add_row(std::move(row));
  }
  return t.markdown();
}

// report.md without its title, description and Reproduce line, and without the convergence
// part's own title, provenance list and notes (shown above the <details> block already);
// headings moved down two levels.
std::string report_body(const std::string& md) {
  std::istringstream in(md);
  std::string line, out;
  bool started = false, skipping = false;
  while (std::getline(in, line)) {
    if (!started) {
      if (line.rfind("## ", 0) != 0) continue;
      started = true;
    }
    if (line.rfind("# ", 0) == 0) {  // a nested document's title: skip to its first real section
      skipping = true;
      continue;
    }
    if (skipping) {
      if (line.rfind("## ", 0) != 0 || line == "## Provenance") continue;
      skipping = false;
    }
    if (!line.empty() && line[0] == '#') line = "##" + line;
    out += line + "\n";
  }
  return out;
}

std::string duration_text(double s) {
  if (std::isnan(s)) return "—";
  if (s < 90) return fmt("%.1f s", s);
  return fmt("%.1f min", s / 60);
}

std::string anchor_of(const std::string& name) {
  std::string a;
  for (char c : name)
    a += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_') ? char(std::tolower(c)) : '-';
  return a;
}

std::string headline(const Study& s) {
  // With a gate: its verdict (the fit itself when there is one verdict); else the fitted
  // orders at the last output time of each series.
  if (!s.gate.is_null() && s.gate.contains("verdicts") && s.gate["verdicts"].is_array()) {
    const auto& v = s.gate["verdicts"];
    std::size_t n_ok = 0;
    for (const auto& g : v) n_ok += g.value("as_expected", false) ? 1 : 0;
    if (v.size() == 1)
      return text(v[0], "detail") + " at " + trev_text(number(s.gate, "revolutions")) + "; gate " +
             (v[0].value("passed", false) ? "pass" : "fail") + (n_ok == 1 ? " as expected" : ", **NOT as expected**");
    return "gate: " + std::to_string(n_ok) + " of " + std::to_string(v.size()) + " verdicts as expected" +
           (n_ok == v.size() ? "" : " (**not all**)");
  }
  const json& series = s.conv.contains("series") ? s.conv["series"] : json::array();
  std::string h;
  std::set<std::string> seen;
  for (auto it = series.rbegin(); it != series.rend(); ++it) {
    const std::string k = series_name(*it);
    if (!seen.insert(k).second) continue;
    const json& fit = it->contains("fit") ? (*it)["fit"] : json();
    const double p = number(fit, "order");
    const std::string v = text(*it, "variant");
    h = (v.empty() ? text(*it, "quantity") : v) + " " +
        (text(fit, "status") == "asymptotic" && !std::isnan(p) ? fmt("%.2f", p) : std::string("n.a.")) +
        (h.empty() ? "" : ", " + h);
  }
  return h.empty() ? "—" : "orders: " + h;
}

}  // namespace

std::string render_reports_readme(const fs::path& reports_dir, const Provenance& prov,
                                  std::vector<std::string>* notes) {
  std::error_code ec;
  if (!fs::is_directory(reports_dir, ec)) throw std::runtime_error(reports_dir.string() + " is not a directory");
  std::vector<fs::path> dirs;
  for (const auto& e : fs::directory_iterator(reports_dir)) {
    if (!e.is_directory()) continue;
    if (fs::is_regular_file(e.path() / "convergence.json"))
      dirs.push_back(e.path());
    else if (notes)
      notes->push_back(e.path().filename().string() + ": no convergence.json, not a study folder; skipped");
  }
  if (dirs.empty())
    throw std::runtime_error(reports_dir.string() +
                             " holds no study folder (<study>/convergence.json); run `make study`");
  const auto& pref = preferred_order();
  auto rank = [&](const fs::path& p) {
    const auto it = std::find(pref.begin(), pref.end(), p.filename().string());
    return it == pref.end() ? pref.size() : static_cast<std::size_t>(it - pref.begin());
  };
  std::sort(dirs.begin(), dirs.end(), [&](const fs::path& a, const fs::path& b) {
    return rank(a) != rank(b) ? rank(a) < rank(b) : a.filename() < b.filename();
  });
  std::vector<Study> studies;
  for (const auto& d : dirs) studies.push_back(read_study(d, notes));

  std::string md = "# kelvin reports\n\n";
  md += "<!-- Generated by `kelvin report` from the study folders beside this file; do not edit by hand. -->\n\n";
  md +=
      "Every table and figure of the studies in this folder, what each shows, the command that made it and the "
      "provenance of its run. `make study` runs the studies, draws the figures (gnuplot, "
      "`studies/figures/`) and regenerates this page; `kelvin report` alone regenerates only the page.\n\n";
  double total = 0;
  bool all_known = true;
  text::Table index({{"study", "", "", Align::none},
                     {"what it measures", "", "", Align::none},
                     {"result", "", "", Align::none},
                     {"cases"},
                     {"compute time"}});
  for (const auto& s : studies) {
    const std::size_t n_cases = s.cases.size() > 1 ? s.cases.size() - 1 : 0;
    index.add_row({Cell::text("[" + s.name + "](#" + anchor_of(s.name) + ")"), Cell::text(text(s.conv, "title")),
                   Cell::text(headline(s)), Cell::text(std::to_string(n_cases)),
                   Cell::text(duration_text(s.compute_seconds))});
    if (std::isnan(s.compute_seconds))
      all_known = false;
    else
      total += s.compute_seconds;
  }
  md += index.markdown();
  md +=
      "\nCompute time: the sum of the cases' wall times (the time-stepping loops, one core each) as recorded in each "
      "`cases.csv`; " +
      std::string(all_known ? "all studies together: " + duration_text(total) : "some studies have no cases.csv") +
      ". Cases reused from an earlier run count with their original time.\n";

  // The paper's claims (DIR/claims.md, made by studies/figures/claims.sh from docs/studies.md):
  // one row per claim with its study, measured result and verdict, here in full, its title
  // line replaced by this section's heading.
  if (std::ifstream in(reports_dir / "claims.md"); in) {
    std::string claims((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (claims.rfind("# ", 0) == 0) claims.erase(0, claims.find('\n') + 1);
    md += "\n## The paper's claims\n\nFrom [claims.md](claims.md):\n" + claims;
    if (!claims.empty() && claims.back() != '\n') md += "\n";
  } else if (notes) {
    notes->push_back("claims.md: not found (bash studies/figures/claims.sh > " + (reports_dir / "claims.md").string() +
                     "); the page has no section on the paper's claims");
  }

  int fig_no = 0;
  for (const auto& s : studies) {
    md += "\n## " + s.name + "\n\n";
    const std::string title = text(s.conv, "title");
    if (!title.empty()) md += "**" + title + "**\n\n";
    if (s.conv.contains("notes") && s.conv["notes"].is_array())
      for (const auto& n : s.conv["notes"])
        if (n.is_string()) md += n.get<std::string>() + "\n\n";
    md += numbers_paragraph(s) + "\n";

    if (!s.figures.empty()) {
      md += "### Figures\n\n";
      for (const auto& f : s.figures) {
        ++fig_no;
        md += "![" + text::markdown_cell(fs::path(f.file).stem().string()) + "](" + s.name + "/" + f.file + ")\n\n";
        md += "*Figure " + std::to_string(fig_no) + " (`" + s.name + "/" + f.file + "`).* " +
              (f.caption.empty() ? std::string("(no caption file)") : f.caption) + "\n\n";
      }
      if (!s.figures_time.empty()) md += "Drawn by `studies/figures/" + s.name + ".gp`: " + s.figures_time + ".\n\n";
    }
    if (s.work_precision && !s.work_precision->rows.empty()) {
      const WorkPrecisionTable& wp = *s.work_precision;
      md += "### Work precision\n\n";
      md +=
          "Error against cost for every (N, M) of the study: which particle count and loop resolution reach a "
          "target accuracy most cheaply (`work_precision.md`, `.csv`, `.tex`, `.json`; figure `work_precision.png`). " +
          reading_paragraph(wp) + "\n\n";
      for (const auto& n : wp.notes) md += n + "\n\n";
      md += work_precision_markdown_rows(wp) + "\n";
    }
    const std::string ft = fits_table(s);
    if (!ft.empty()) md += "### Fitted orders\n\n" + ft + "\n";
    const std::string gt = gate_table(s);
    if (!gt.empty()) md += "### Gate\n\n" + gt + "\n";
    const std::string ct = cases_table(s);
    if (!ct.empty()) md += "### Cases\n\n" + ct + "\n";

    md += "### How it was made\n\n";
    const json& p = s.conv.contains("provenance") ? s.conv["provenance"] : json::object();
    md += "`make study-" + s.name +
          "` (one `kelvin study --case` per case, then the merge); the merge that wrote "
          "these tables:\n\n```sh\n" +
          text(p, "command") + "\n```\n\n";
    std::string plist;
    for (auto it = p.begin(); it != p.end(); ++it)
      if (it.key() != "command" && it.value().is_string())
        plist += (plist.empty() ? "" : ", ") + it.key() + " `" + it.value().get<std::string>() + "`";
    if (!plist.empty()) md += "Provenance: " + plist + ".\n\n";
    if (!s.files.empty()) {
      md += "Files:";
      bool first = true;
      for (const auto& f : s.files) {
        if (fs::path(f).extension() == ".png" || fs::path(f).extension() == ".txt") continue;
        md += std::string(first ? " " : ", ") + "[" + f + "](" + s.name + "/" + f + ")";
        first = false;
      }
      md += ".\n\n";
    }
    if (!s.report_md.empty()) {
      md +=
          "<details>\n<summary>Every table of the study (its <code>report.md</code>: cases, gate, and per series the "
          "levels with local orders and dropped points)</summary>\n\n" +
          report_body(s.report_md) + "\n</details>\n";
    }
  }
  md += "\n---\n\nThis page: `" + prov.command_line + "`, commit `" + prov.commit + "`, " + prov.date + ", host `" +
        prov.host + "`.\n";
  return md;
}

}  // namespace kelvin::study
