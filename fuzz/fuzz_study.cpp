// libFuzzer target for the study-file parser: kelvin::study::parse_study
// at both sizes ("report", and "smoke", which applies the [smoke] table).
//
// Input: the bytes are the study file's text. The expected outcome for bad input is
// kelvin::study::StudyError (study_spec.hpp). A finding, reported by libFuzzer: any other
// exception (it escapes, so std::terminate aborts), a crash, a sanitizer report, a hang, and for
// input that parses, a specification that breaks what the parser promises: at least one axis,
// fit and variant; every axis at least 3 distinct, positive, monotone levels; every fit on one
// of the study's axes.
//
// The cases are not expanded (expand_cases reads the base case file from disk; the case-file
// parser has its own target, fuzz_config). A [reference] table makes the parser look for
// <dir>/index.json relative to the fake file name below, which does not exist: that is an error.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "fuzz/toml_known_bugs.hpp"
#include "studies/study_spec.hpp"

namespace {

constexpr std::string_view k_source = "fuzz-study/fuzz.toml";

void check(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "fuzz_study: FINDING: %s\n", what);
  std::abort();
}

void check_spec(const kelvin::study::StudySpec& s) {
  check(!s.axes.empty(), "no axes");
  check(!s.fits.empty(), "no fits");
  check(!s.variants.empty(), "no variants");
  check(!s.name.empty(), "no name");
  for (const auto& a : s.axes) {
    check(a.name == "M" || a.name == "dt" || a.name == "N", "unknown axis name");
    check(a.values.size() >= 3, "axis with fewer than 3 levels");
    for (double v : a.values) check(std::isfinite(v) && v > 0, "axis value not finite and positive");
    const bool inc = std::is_sorted(a.values.begin(), a.values.end());
    const bool dec = std::is_sorted(a.values.rbegin(), a.values.rend());
    check(inc || dec, "axis values not monotone");
  }
  for (const auto& f : s.fits) {
    check(s.axis(f.axis) != nullptr, "fit on an axis the study does not have");
    check(f.order_from_integrator || std::isfinite(f.order) || std::isnan(f.order), "fit order infinite");
    check(f.tolerance > 0 && f.window_tolerance > 0 && f.floor >= 0, "fit tolerances out of range");
  }
  if (s.gate.enabled) check(s.gate.low < s.gate.high, "gate.low not below gate.high");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  if (kelvin::fuzz::hits_toml_unreachable(text)) return -1;  // toml++ 3.3.0 bug: toml_known_bugs.hpp
  for (const char* sz : {"report", "smoke"}) {
    try {
      check_spec(kelvin::study::parse_study(text, std::string(k_source), sz));
    } catch (const kelvin::study::StudyError&) {
      // the documented outcome for bad input
    }
  }
  return 0;
}
