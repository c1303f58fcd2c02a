#!/usr/bin/env bash
# reports/claims.md: the table of docs/studies.md section "The paper's claims" (from its header row to
# the end of the file) with the provenance of each report it quotes.
#   bash studies/figures/claims.sh > reports/claims.md
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
echo "# The paper's claims, measured"
echo
echo "Made by \`bash studies/figures/claims.sh > reports/claims.md\` at commit $(git rev-parse --short HEAD): the table of"
echo "docs/studies.md section \"The paper's claims\", with the provenance of the numbers (each report's header;"
echo "\"-dirty\": the study file was not yet committed when it ran, the solver was that of the commit):"
echo
echo "| study | commit of the run | binary | study or config hash | SIMD target | threads |"
echo "|---|---|---|---|---|---|"
g() { grep -m1 "^# $1:" "$2" | sed "s/^# $1: //" || true; }
for s in sph-circulation integrators-circulation alpha nonrotating xsph; do
  f=reports/$s/fits.csv
  echo "| [\`$s\`]($s/report.md) | $(g commit $f) | $(g binary $f) | $(g study_hash $f) | $(g simd_target $f) | $(g threads $f) |"
done
f=reports/av-loops/run/circulation.csv
echo "| [\`av-loops\`](av-loops/summary.md) (viscous run) | $(g commit $f) | (not in run files) | $(g config_hash $f) | $(g simd_target $f) | $(g threads $f) |"
f=reports/disorder/wendland_c2/pv.csv
echo "| [\`disorder\`](disorder/summary.md) (Wendland C2 run; the other runs alike) | $(g commit $f) | (not in run files) | $(g config_hash $f) | $(g simd_target $f) | $(g threads $f) |"
echo
echo "The StaysOnParticle and Viscosity numbers come from \`build/tests/test_sph_circulation\` (its [ measured ] lines);"
echo "the HPM circulation row also from [\`circulation\`](circulation/report.md)."
echo
awk '/^\| claim \| where in the paper/ {on = 1} on' docs/studies.md
