// The points-needed table (studies/points_needed.hpp).
#include "studies/points_needed.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>

#include "io/text.hpp"

namespace kelvin::study {

double points_needed(const std::vector<Point>& points, double target) {
  std::vector<Point> p;
  for (const Point& q : points)
    if (std::isfinite(q.error)) p.push_back(q);
  std::sort(p.begin(), p.end(), [](const Point& a, const Point& b) { return a.value < b.value; });
  double best = NAN;
  for (std::size_t i = p.size(); i-- > 0;) {  // from the finest level down
    if (!(std::abs(p[i].error) <= target)) break;
    best = p[i].value;
  }
  return best;
}

std::vector<PointsNeededRow> build_points_needed(const PointsNeededSpec& spec, const ConvergenceTable& table) {
  std::vector<PointsNeededRow> rows;
  for (const Series& s : table.series()) {
    if (s.axis != "M" || s.points.empty()) continue;
    if (!spec.quantities.empty() &&
        std::find(spec.quantities.begin(), spec.quantities.end(), s.quantity) == spec.quantities.end())
      continue;
    PointsNeededRow r;
    r.t_revolutions = s.t_revolutions;
    r.quantity = s.quantity;
    r.variant = s.variant;
    for (double t : spec.targets) r.needed.push_back(points_needed(s.points, t));
    for (const Point& p : s.points) {
      if (p.value > r.finest_M && std::isfinite(p.error)) r.finest_M = p.value, r.finest_error = p.error;
      if (!p.excluded.empty()) r.note = "excluded from the fits: " + p.excluded;
    }
    rows.push_back(r);
  }
  std::stable_sort(rows.begin(), rows.end(), [](const PointsNeededRow& a, const PointsNeededRow& b) {
    return std::tie(a.t_revolutions, a.quantity) < std::tie(b.t_revolutions, b.quantity);
  });
  return rows;
}

std::vector<std::pair<std::string, std::string>> format_points_needed(const PointsNeededSpec& spec,
                                                                      const std::vector<PointsNeededRow>& rows,
                                                                      const ConvergenceTable& table) {
  using text::Cell;
  std::vector<text::Column> cols = {{"revolutions", "T [rev]", "$T$ [rev]"},
                                    {"quantity", "quantity", "", text::Align::left},
                                    {"variant", "variant", "", text::Align::left}};
  for (double t : spec.targets) {
    const std::string e = text::number("%.0e", t);
    cols.push_back({"M_for_" + e, "M for |e| <= " + e, ""});
  }
  cols.push_back({"finest_M", "finest M", ""});
  cols.push_back({"error_at_finest_M", "e at finest M", ""});
  cols.push_back({"note", "note", "", text::Align::left});
  text::Table tab(cols);
  for (const PointsNeededRow& r : rows) {
    std::vector<Cell> c = {Cell::number(r.t_revolutions, "%g"), Cell::text(r.quantity), Cell::text(r.variant)};
    for (double m : r.needed)
      c.push_back(std::isfinite(m) ? Cell::integer(static_cast<long long>(m))
                                   : Cell::text("not reached with M <= " + std::to_string(static_cast<long long>(r.finest_M))));
    c.push_back(Cell::integer(static_cast<long long>(r.finest_M)));
    c.push_back(Cell::sci(r.finest_error));
    c.push_back(Cell::text(r.note));
    tab.add_row(std::move(c));
  }
  std::string md = "# Points needed: " + table.title() + "\n\n## Provenance\n\n";
  md += text::markdown_bullets(table.provenance());
  std::string csv = text::comment_lines("# ", table.provenance());
  const std::string how =
      "The fewest points M of the study's levels at which |e_M| <= target holds at that M and at every finer "
      "level (the study's own records, ring 0 sub-sampled: the tracers are passive, so every M-th tracer of the "
      "finest ring is a ring of M); `not reached` when even the finest level misses it. Written by the study's "
      "merge from its [points_needed] table (studies/points_needed.hpp).";
  md += "\n" + how + "\n\n";
  csv += "# " + how + "\n";
  for (const auto& n : table.notes()) md += n + "\n\n";
  md += tab.markdown();
  csv += tab.csv();
  return {{"points_needed.md", md}, {"points_needed.csv", csv}};
}

}  // namespace kelvin::study
