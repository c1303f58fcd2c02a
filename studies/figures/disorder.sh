#!/usr/bin/env bash
# Disorder over time (studies/disorder.toml; paper section 5, "such flows tend to a statistically
# uniform state of disorder"):
#   studies/figures/disorder.sh DIR
# reads the runs DIR/{wendland_c2,cubic_spline,gaussian,gaussian_c2,hpm}/ (summary.json particle_noise,
# pv.csv, loops.csv) and writes DIR/disorder.dat (a block per run: t, r = E_noise/K, u-bar PV drift_rms,
# loop length / initial length), DIR/summary.md (the time scales per run) and DIR/disorder.png (gnuplot,
# studies/figures/disorder.gp). Definitions (also in summary.md):
#   r(t)      = E_noise / K, E_noise = sum_k m_k |u_k - u-bar(X_k)|^2 / 2 (eq. 3.4's u-bar: SPH with its
#               kernel, HPM on its grid), K the kinetic energy, at the output times (every 0.05);
#   t_dis     = the first output time with r >= 0.01 (1% of the kinetic energy is particle-scale noise);
#   sigma_max = the largest ln(r(t_i+1) / r(t_i)) / (t_i+1 - t_i) over consecutive outputs: the e-folding
#               rate of the noise's growth phase (1/sigma_max its e-folding time);
#               (shown only where r grew at least tenfold: otherwise it is the fluctuation of r);
#   saturated = r changed by less than 20% over the last time unit (t = 3 to 4).
# Exit 1 when an input is missing.
set -euo pipefail
dir=$1
runs=(wendland_c2 cubic_spline gaussian gaussian_c2 hpm)
labels=("SPH Wendland C2" "SPH M4 (cubic spline)" "SPH Gaussian (truncated at 3 hs)" "SPH Gaussian, C2 cut" "HPM (32^2 grid, alpha = 2 dx)")
for r in "${runs[@]}"; do
  for f in summary.json pv.csv loops.csv; do
    [ -f "$dir/$r/$f" ] || { echo "disorder.sh: missing $dir/$r/$f" >&2; exit 1; }
  done
done
series() {  # t r drift_rms length/length0 of one run
  local d=$1
  # summary.json is written by kelvin (nlohmann, 2-space indent, keys sorted): each particle_noise
  # entry holds "relative" before "t".
  awk '/"particle_noise"/ {f = 1; next} f && /^  \]/ {f = 0}
       f && /"relative"/ {gsub(/[",]/, ""); r = $2}
       f && /"t":/ {gsub(/[",]/, ""); print $2, r}' "$d/summary.json" > /tmp/disorder_noise.$$
  awk -F, '!/^#/ && $1 != "t" {print $1, $8}' "$d/pv.csv" > /tmp/disorder_pv.$$
  awk -F, '!/^#/ && $1 != "t" && $3 == 0 {if (!n++) l0 = $5; print $1, $5 / l0}' "$d/loops.csv" > /tmp/disorder_loop.$$
  paste -d ' ' /tmp/disorder_noise.$$ /tmp/disorder_pv.$$ /tmp/disorder_loop.$$ | awk '{print $1, $2, $4, $6}'
  rm -f /tmp/disorder_noise.$$ /tmp/disorder_pv.$$ /tmp/disorder_loop.$$
}
: > "$dir/disorder.dat"
table=""
for i in "${!runs[@]}"; do
  r=${runs[$i]}
  s=$(series "$dir/$r")
  { echo "# ${labels[$i]}"; echo "$s"; echo; echo; } >> "$dir/disorder.dat"
  row=$(echo "$s" | awk -v name="${labels[$i]}" '
    NR == 1 {r0 = $2}
    {t[NR] = $1; r[NR] = $2; pv[NR] = $3; len[NR] = $4; n = NR
     if (NR > 1 && r[NR - 1] > 0 && $2 > 0) {s = log($2 / r[NR - 1]) / ($1 - t[NR - 1]); if (s > smax) {smax = s; ts = t[NR - 1]}}
     if (td == "" && $2 >= 0.01) {td = $1; pvd = $3; lend = $4}}
    END {tend = t[n]; for (i = n; i >= 1 && t[i] >= tend - 1 - 1e-9; i--) k = i
         sat = (r[n] - r[k]) / r[k]; sat = sat < 0 ? -sat : sat
         grew = r[n] / r0 >= 10  # sigma_max of a series that did not grow tenfold is its fluctuation
         printf "| %s | %.2e | %.2e | %.3g | %s | %s | %s | %s | %.3g | %.3g |\n", name, r0, r[n], r[n] / r0,
                (td == "" ? sprintf("not reached (ordered to t = %g)", tend) : sprintf("%g", td)),
                (grew ? sprintf("%.1f", smax) : "-"), (grew ? sprintf("%.3g", 1 / smax) : "-"),
                (sat < 0.2 ? "yes" : "no (" sprintf("%+.0f%%", 100 * (r[n] - r[k]) / r[k]) " in the last time unit)"),
                pv[n], len[n]}')
  table+="$row"$'\n'
done
commit=$(awk -F': ' '/^# commit:/ {print $2; exit}' "$dir/wendland_c2/pv.csv")
{
  echo "# Disorder over time: SPH per kernel against HPM (reference case, t = 0 ... 4)"
  echo
  echo "Made by \`make study-disorder\` (studies/disorder.toml, 128^2 particles, SPH hs = 1.3 dp and dt = 0.0025,"
  echo "HPM dt = 0.01; \`bash studies/figures/disorder.sh reports/disorder\` for the tables and figure), commit $commit."
  echo
  echo "Definitions: r(t) = E_noise / K with E_noise = sum_k m_k |u_k - u-bar(X_k)|^2 / 2 and u-bar the mass-weighted"
  echo "velocity of eq. 3.4 (SPH: with its own kernel, SphModel::mean_velocity; HPM: on its 32^2 grid), K the kinetic"
  echo "energy, at the output times (every 0.05 time units). **t_dis** = the first output time with r >= 0.01 (1% of"
  echo "the kinetic energy is particle-scale noise); **sigma_max** = the largest ln(r(t_i+1)/r(t_i)) / (t_i+1 - t_i)"
  echo "between consecutive outputs (the e-folding rate of the growth phase, per time unit; shown where r grew at least"
  echo "tenfold); saturated = r changed by"
  echo "less than 20% over the last time unit. PV drift: RMS drift of the u-bar PV at the particles (pv.csv drift_rms,"
  echo "relative to the PV anomaly scale, both methods on the 32^2 PV grid). Loop: length of the circle of radius 1"
  echo "(3200 tracers) over its initial length."
  echo
  echo "| run | r(0) | r(4) | r(4)/r(0) | t_dis (r >= 0.01) | sigma_max [1/time] | e-folding time 1/sigma_max | saturated | u-bar PV drift at t = 4 | loop length / initial at t = 4 |"
  echo "|---|---:|---:|---:|---:|---:|---:|---|---:|---:|"
  printf '%s' "$table"
  echo
  echo "Figure: disorder.png (r(t), the PV drift and the loop length against t, a line per run)."
} > "$dir/summary.md"
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
if command -v gnuplot >/dev/null 2>&1; then
  gnuplot -e "dir='$dir'" "$here/disorder.gp"
else
  echo "disorder.sh: gnuplot is not installed: no disorder.png (apt-get install gnuplot-nox)" >&2
fi
echo "disorder.sh: wrote $dir/summary.md, $dir/disorder.dat"
