# Figure of the controls study: e_M against M at the gate's time for the correct scheme and
# every negative control, in the plain placement and translated by half a period.
#   gnuplot -e "dir='reports/controls'" studies/figures/controls.gp [-e "T=3"]
# Reads dir/plot_index.dat, dir/plot_data.dat and dir/gate.json (verdicts). Writes into dir:
#   controls_circulation.png/.txt  two panels: variants without "-translated" (left) and with
#                                  it (right); per variant |e_M| against M, its fit and its gate
#                                  verdict in the legend
load system("dirname '".ARG0."'")."/common.gp"
if (!exists("T")) T = 3

idx = dir."/plot_index.dat"
dat = dir."/plot_data.dat"
gate = dir."/gate.json"
f = idx; @NEED
f = dat; @NEED

# Gate verdict per variant from gate.json (nlohmann::json writes each verdict's keys sorted,
# "passed" before "variant"): "pass" / "fail", "" when there is no gate file or verdict.
verdict_of(v) = !file_exists(gate) ? "" : system(sprintf("awk '/\"passed\":/ {p = ($2 ~ /true/) ? \"pass\" : \"fail\"} /\"expect\":/ {e = $2; gsub(/[\",]/, \"\", e)} /\"variant\":/ {n = $0; sub(/^[^:]*: *\"/, \"\", n); sub(/\".*$/, \"\", n); if (n == \"%s\") print p \" (expected \" e \")\"}' '%s'", v, gate))

# Series at T per placement, in file order.
sel(translated) = index_field(idx, sprintf('$2 == "circulation" && $3 == "M" && $4 == %g && (%s index($0, "-translated\"") > 0)', T, translated ? "" : "!"), 1)
left = sel(0)
right = sel(1)
nl = words(left)
nr = words(right)
if (nl + nr == 0) { print sprintf("controls.gp: no circulation series at T = %g in %s", T, idx); exit status 1 }

# Colour by the variant's base name (without "-translated"), in order of first appearance.
bases = ""
base_of(v) = (strstrt(v, "-translated") > 0) ? v[1:strstrt(v, "-translated") - 1] : v
n_all = nl + nr
array blk[n_all]; array name[n_all]; array ord[n_all]; array lcon[n_all]; array fx0[n_all]; array fx1[n_all]
array nu[n_all]; array ndr[n_all]; array col[n_all]; array verdict[n_all]
any_dropped = 0
summary = ""
do for [k = 1:n_all] {
  blk[k] = int(k <= nl ? word(left, k) : word(right, k - nl))
  name[k] = variant_of(idx, blk[k])
  b = base_of(name[k])
  pos = 0
  do for [j = 1:words(bases)] { if (word(bases, j) eq b) { pos = j } }
  if (pos == 0) { bases = bases . " " . b; pos = words(bases) }
  col[k] = pos
  ord[k] = order_of(idx, blk[k])
  lcon[k] = logc_of(idx, blk[k])
  fx0[k] = col_min(dat, blk[k], 1)
  fx1[k] = col_max(dat, blk[k], 1)
  nu[k] = n_used(dat, blk[k])
  ndr[k] = n_dropped(dat, blk[k])
  any_dropped = any_dropped + ndr[k]
  verdict[k] = verdict_of(name[k])
}
gate_ok = !file_exists(gate) ? -1 : int(system(sprintf("awk '/^  \"ok\":/ {print ($2 ~ /true/) ? 1 : 0}' '%s'", gate)))
summary = gate_ok < 0 ? "No gate file." : (gate_ok ? "Every gate verdict is as expected (see the legends)." : "NOT every gate verdict is as expected (see the legends and gate.md).")
entry(k) = sprintf("%s: %s%s", base_of(name[k]), isnan(ord[k]) ? "not asymptotic" : sprintf("order %.2f", ord[k]), \
                   verdict[k] eq "" ? "" : ", gate ".verdict[k])
fitline(k, x) = isnan(ord[k]) ? 1/0 : exp(lcon[k]) * (1.0 / x) ** ord[k]
# Point types by colour slot (filled, and its open twin for dropped points); the first
# variant (the correct scheme) drawn large, so a control that coincides with it stays visible.
# More variants than the eight colours of common.gp: slot s takes colour (s - 1) mod 8 + 1 and
# the s-th point type, so slots that share a colour differ in their symbols.
array pt_filled[12] = [7, 5, 9, 13, 11, 15, 7, 5, 13, 9, 15, 11]
array pt_open[12] = [6, 4, 8, 12, 10, 14, 6, 4, 12, 8, 14, 10]
psize(k) = col[k] == 1 ? 2.2 : 1.2
lc_of(k) = colour[(col[k] - 1) % 8 + 1]
pt_of(k, filled) = filled ? pt_filled[(col[k] - 1) % 12 + 1] : pt_open[(col[k] - 1) % 12 + 1]

stats dat using 1 nooutput
Mlo = STATS_min; Mhi = STATS_max
stats dat using 4 nooutput
elo = STATS_min; ehi = STATS_max

fig = "controls_circulation"
canvas_w = 1300; canvas_h = 680; @SIZE
set output dir."/".fig.".png"
caption_width = 190
caption = sprintf("Negative controls (docs/method.md sections 3 and 7) beside the correct schemes: relative circulation error |e_M| against loop resolution M at T = %s, left in the case's own placement, right translated by half a period (the loop then crosses the periodic boundary). Solid lines: least-squares fits; dotted: the points joined%s. The gate passes an asymptotic order whose 95 percent confidence interval lies in [1.8, 2.2]; the correct scheme must pass, each control fail in at least one placement. %s", fmt_rev(T), (any_dropped > 0 ? "; open symbols: points the fit dropped" : ""), summary)
@WRAP
cap_h = (n_lines * caption_px + caption_bottom_px + 10) / canvas_h
@CAPTION
set multiplot layout 1, 2 title sprintf("Circulation error of the correct scheme and each negative control at T = %s (reference case, HPM)", fmt_rev(T)) font ",12" \
    margins 0.07, 0.99, cap_h + 0.09, 0.90 spacing 0.07, 0.0
set logscale xy
set xrange [Mlo / 1.35 : Mhi * 1.35]
set yrange [elo / 10 : ehi * 1e6]  # room for the key: a row per variant
set format y "10^{%L}"
eval "set xtics ".level_tics(dat)
set xlabel "loop resolution M (tracers on the loop)"
set key top left Left reverse font ",9" samplen 2 maxrows 14 width -5
do for [side = 0:1] {
  k0 = side == 0 ? 1 : nl + 1
  k1 = side == 0 ? nl : nl + nr
  set title (side == 0 ? "case placement (loop inside the box)" : "translated by half a period (loop crosses the boundary)") font ",11"
  if (side == 0) { set ylabel "|e_M| = |C_M(T) - C_M(0)| / |C_M(0)|" } else { unset ylabel }
  if (side == 1) { unset label 99 }
  if (k1 >= k0) {
    plot \
      for [k = k0:k1] dat index blk[k] using 1:4 with lines dt 3 lw 1.0 lc rgb lc_of(k) notitle, \
      for [k = k0:k1] dat index blk[k] using 1:($5 == 1 ? $4 : 1/0) with points pt pt_of(k, 1) ps psize(k) lc rgb lc_of(k) title entry(k) noenhanced, \
      for [k = k0:k1] dat index blk[k] using 1:($5 == 0 ? $4 : 1/0) with points pt pt_of(k, 0) ps psize(k) lw 1.4 lc rgb lc_of(k) notitle, \
      for [k = k0:k1] [x = fx0[k] : fx1[k]] '+' using (x):(fitline(k, x)) with lines lw 1.6 lc rgb lc_of(k) notitle, \
      NaN with points pt 6 ps 1.5 lw 1.4 lc rgb "black" title (any_dropped > 0 ? "open symbols: dropped by the fit" : "")
  } else {
    plot NaN title "no series"
  }
}
unset multiplot
unset output
