# Figure of the schemes study: e_M against M for HPM and each SPH kernel, at the gate's time.
#   gnuplot -e "dir='reports/schemes'" studies/figures/schemes.gp [-e "T=3"]
# Reads dir/plot_index.dat and dir/plot_data.dat. Writes into dir:
#   schemes_circulation.png/.txt  |e_M| against M per scheme at T = 3 revolutions (a scheme
#                                 without a series at T uses its earliest output time, named in
#                                 the legend), fitted lines where a fit is asymptotic
# Called by other studies' scripts (sph-circulation.gp) with T, fig, what and where set first.
# More than 8 series reuse the 8 colours in turn.
load system("dirname '".ARG0."'")."/common.gp"
if (!exists("T")) T = 3
if (!exists("fig")) fig = "schemes_circulation"
if (!exists("what")) what = "per scheme"
if (!exists("where")) where = "for HPM and SPH with each kernel"

idx = dir."/plot_index.dat"
dat = dir."/plot_data.dat"
f = idx; @NEED
f = dat; @NEED

# One series per variant: the one at T, else the variant's earliest time.
pick = system(sprintf("awk '!/^#/ && NF >= 8 && $2 == \"circulation\" && $3 == \"M\" {v = $0; sub(/^[^\"]*\"/, \"\", v); sub(/\".*$/, \"\", v); if (!(v in best) || ($4 == %g) || (bt[v] != %g && $4 < bt[v])) {best[v] = $1; bt[v] = $4}; if (!(v in seen)) {seen[v] = 1; order[++n] = v}} END {for (i = 1; i <= n; i++) print best[order[i]]}' '%s' | tr '\\n' ' '", T, T, idx))
ns = words(pick)
if (ns == 0) { print "schemes.gp: no circulation series on the M axis in ".idx; exit status 1 }
array blk[ns]; array name[ns]; array ord[ns]; array lcon[ns]; array fx0[ns]; array fx1[ns]; array nu[ns]; array ndr[ns]; array trev[ns]
summary = ""
any_dropped = 0
other_T = 0
do for [k = 1:ns] {
  blk[k] = int(word(pick, k))
  name[k] = variant_of(idx, blk[k])
  trev[k] = trev_of(idx, blk[k])
  other_T = other_T + (trev[k] != T)
  ord[k] = order_of(idx, blk[k])
  lcon[k] = logc_of(idx, blk[k])
  fx0[k] = col_min(dat, blk[k], 1)
  fx1[k] = col_max(dat, blk[k], 1)
  nu[k] = n_used(dat, blk[k])
  ndr[k] = n_dropped(dat, blk[k])
  any_dropped = any_dropped + ndr[k]
  summary = summary . sprintf("%s%s %s", (k > 1 ? ", " : ""), name[k], fmt_order(ord[k]))
}
label_of(k) = name[k] . (trev[k] != T ? sprintf(" (T = %g rev)", trev[k]) : "")

stats dat using 1 nooutput
Mlo = STATS_min; Mhi = STATS_max
stats dat using 4 nooutput
elo = STATS_min; ehi = STATS_max

canvas_w = 1150; canvas_h = 660; @SIZE
set output dir."/".fig.".png"
set logscale xy
set xrange [Mlo / 1.35 : Mhi * 1.35]
set yrange [elo / 10 : ehi * 20]
set format y "10^{%L}"
eval "set xtics ".level_tics(dat)
set xlabel "loop resolution M (tracers on the loop)"
set ylabel "|e_M| = |C_M(T) - C_M(0)| / |C_M(0)|   (dimensionless)"
set title sprintf("Circulation error against loop resolution %s at T = %s (reference case)", what, fmt_rev(T)) font ",12" offset 12, 0
set key outside right top Left reverse width -4
fitline(k, x) = isnan(ord[k]) ? 1/0 : exp(lcon[k]) * (1.0 / x) ** ord[k]
caption = sprintf("Relative circulation error |e_M| of the tracer loop against its resolution M at T = %s %s (dotted: the measured points joined; solid: least-squares fits where the fit is asymptotic%s).%s Fitted orders: %s.", \
                  fmt_rev(T), where, (any_dropped > 0 ? "; open symbols: points the fit dropped" : ""), other_T > 0 ? " A scheme run to an earlier time only is shown there (legend)." : "", summary)
caption_width = 170
@CAPTION
@CAPTION_MARGIN
plot \
  for [k = 1:ns] dat index blk[k] using 1:4 with lines dt 3 lw 1.0 lc rgb colour[(k - 1) % 8 + 1] notitle, \
  for [k = 1:ns] dat index blk[k] using 1:($5 == 1 ? $4 : 1/0) with points pt 7 ps 1.4 lc rgb colour[(k - 1) % 8 + 1] \
      title fit_title(label_of(k), ord[k], nu[k], nu[k] + ndr[k]) noenhanced, \
  for [k = 1:ns] dat index blk[k] using 1:($5 == 0 ? $4 : 1/0) with points pt 6 ps 1.6 lw 1.5 lc rgb colour[(k - 1) % 8 + 1] notitle, \
  for [k = 1:ns] [x = fx0[k] : fx1[k]] '+' using (x):(fitline(k, x)) with lines lw 1.8 lc rgb colour[(k - 1) % 8 + 1] notitle, \
  NaN with lines lw 1.8 lc rgb "black" title "solid lines: least-squares fits |e| = C M^{-p}", \
  NaN with points pt 6 ps 1.6 lw 1.5 lc rgb "black" title (any_dropped > 0 ? "open symbols: dropped by the fit" : "")
unset output
