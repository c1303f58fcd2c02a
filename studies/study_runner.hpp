#pragma once
// Running a study (issue 3 item 5): every case is independent. A case's record is stored as
// <work>/<config hash>.json the moment it finishes (atomically), so an interrupted study
// resumes, and cases can run in any order or in parallel (make -j, GNU parallel, job arrays).
// A record is reused only when it was made by the same binary (its content hash) on the same
// number of threads: results of another build or thread count are recomputed, never mixed in
// silently. Merging reads all records, builds the
// one convergence table and the case table, evaluates the gate, and writes the report files.
#include <cstddef>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "solver/provenance.hpp"
#include "solver/run.hpp"
#include "studies/convergence.hpp"
#include "studies/study_spec.hpp"

namespace kelvin::reference {
struct ReferenceSet;
}

namespace kelvin::study {

// What a study keeps of one run: everything the fits and tables read, nothing more.
struct CaseRecord {
  std::string hash, binary, variant, label;
  std::string role;  // as CaseSpec::role: "" a case of the fits, "timing" a work-precision timing case
  std::vector<std::pair<std::string, double>> axis_values;
  nlohmann::json config, provenance;
  double revolution_period = 0;
  std::vector<CirculationRow> circulation;
  std::vector<LoopRow> loops;
  // Per output time t, the named numbers the inter-case fits read (see known_quantities()):
  // "energy" = max |dH|/available over [0, t]; "pv_drift", "enstrophy_*", "stokes_*" from the
  // PV diagnostics; "depth_l2", "pv_l2", ... against an Eulerian reference, when the study has one.
  struct OutputMetrics {
    double t = 0;
    std::map<std::string, double> values;
  };
  std::vector<OutputMetrics> metrics;
  // (H(t) - H(0)) / available energy, thinned to at most ~2000 rows: in each bin of the run the
  // sample of largest |error| is kept, so the envelope survives the thinning.
  std::vector<std::pair<double, double>> energy_series;
  double max_energy_error = 0;
  double energy_drift_per_rev = 0;  // slope of the per-revolution envelope of |dH|/available
  double energy_drift_share = 0;    // slope x run length / max error: ~1 secular, ~0 bounded
  double momentum_drift = 0;        // max |P(t) - P(0)| / sqrt(2 mass kinetic(0))
  long steps = 0;
  double wall_seconds = 0, steps_per_second = 0, ns_per_particle_step = 0;
  std::size_t n_particles = 0, n_tracers = 0;
};

nlohmann::json to_json(const CaseRecord& r);
CaseRecord case_record_from_json(const nlohmann::json& j);  // throws on a malformed record

// Content hash of the running executable: kelvin::executable_hash() (solver/provenance.hpp).
const std::string& binary_hash();

// Distil a run into a record; with a reference, the errors of its snapshots against it.
CaseRecord make_case_record(const CaseSpec& c, const RunRecord& rec, const Provenance& prov,
                            const reference::ReferenceSet* ref = nullptr);

// Errors of a snapshot's gridded depth and PV against a reference snapshot of the same time, on
// the coarser of the two node sets (the grids nest: one size divides the other); throws
// StudyError when they do not. Keys depth_l2, depth_max, pv_l2, pv_max (see known_quantities).
std::map<std::string, double> reference_errors(const Snapshot& s, const reference::ReferenceSet& ref);

// The stored record of case c in `work`, if there is one from this binary.
std::optional<CaseRecord> load_case_record(const std::filesystem::path& work, const CaseSpec& c);

// Run case c unless a record exists; returns the record and whether it was computed.
using CaseProgress = std::function<void(long step, long n_steps, double t)>;
CaseRecord run_or_load_case(const CaseSpec& c, const std::filesystem::path& work,
                            const Provenance& prov, bool* computed = nullptr,
                            const CaseProgress& progress = {},
                            const reference::ReferenceSet* ref = nullptr);

struct GateVerdict {
  std::string variant, expect;
  bool passed = false;      // within(fit, low, high)
  bool as_expected = false; // passed matches expect ("any" always)
  Fit fit;
  std::string detail;
};

struct WorkPrecisionTable;  // studies/work_precision.hpp

struct StudyResult {
  ConvergenceTable table;
  std::vector<CaseRecord> records;  // in case order
  std::vector<GateVerdict> gate;
  // With [work_precision]: the work-precision table (its rows empty otherwise).
  std::shared_ptr<const WorkPrecisionTable> work_precision;
  bool gate_ok() const;
};

// Build the convergence table (and gate verdicts, and with [work_precision] the work-precision
// table) from the records of every case (timing cases are not fitted); throws
// StudyError naming the missing cases if any record is absent.
StudyResult merge_study(const StudySpec& spec, const std::vector<CaseSpec>& cases,
                        const std::vector<CaseRecord>& records, const Provenance& prov);

// Render and write every report file of the study into `out` (atomically, all or none):
// errors.csv, fits.csv, cases.csv, convergence.{md,tex,json}, gate.{md,json} (with a gate),
// work_precision.{md,csv,tex,json,dat} (with [work_precision]), and report.md.
// With `work`, the cases' snapshot text files are copied into out/snapshots/ (one folder per
// case label when the study has several cases).
std::vector<std::string> write_study_outputs(const std::filesystem::path& out, const StudySpec& spec,
                                             const StudyResult& result, const Provenance& prov,
                                             const std::filesystem::path& work = {});

}  // namespace kelvin::study
