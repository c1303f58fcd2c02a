#pragma once
// The points-needed table of a study with an M axis and a [points_needed] table
// (studies/merger.toml): per output time, quantity (loop quadrature, docs/method.md section 5.1)
// and variant (e.g. uniform against adapted loops, section 5.2), the fewest points M of the
// study's levels at which |e_M| <= target holds at that M and at every finer level. A target no
// level reaches is "not reached with M <= M_max" with |e| at M_max; a series whose points the
// study excludes (a disordered run) keeps its numbers, with the exclusion in the note.
// Written as points_needed.md (provenance, notes, table) and points_needed.csv ('#' provenance
// lines, then the table) with io/text.hpp's Table.
#include <string>
#include <utility>
#include <vector>

#include "studies/convergence.hpp"
#include "studies/study_spec.hpp"

namespace kelvin::study {

struct PointsNeededRow {
  double t_revolutions = 0;
  std::string quantity, variant;
  std::vector<double> needed;  // per target: the M, or NaN when not reached
  double finest_M = 0, finest_error = 0;
  std::string note;  // the exclusion, or ""
};

// The smallest level M with |e| <= target there and at every finer level (points with a
// non-finite error are skipped), or NaN.
double points_needed(const std::vector<Point>& points, double target);

std::vector<PointsNeededRow> build_points_needed(const PointsNeededSpec& spec, const ConvergenceTable& table);

// The two files (name, contents).
std::vector<std::pair<std::string, std::string>> format_points_needed(const PointsNeededSpec& spec,
                                                                      const std::vector<PointsNeededRow>& rows,
                                                                      const ConvergenceTable& table);

}  // namespace kelvin::study
