# Figures of the energy study: the energy error of each integrator against time, and its
# largest value against dt with the fitted orders.
#   gnuplot -e "dir='reports/energy'" studies/figures/energy.gp
# Reads dir/plot_index.dat, dir/plot_data.dat and dir/energy_series.dat (one block per case,
# labelled "# index k: <integrator> dt=<dt>"). Writes into dir:
#   energy_time.png/.txt  (H(t) - H(0)) / available energy against time, a panel per integrator,
#                         a curve per dt
#   energy_dt.png/.txt    max |H(t) - H(0)| / available energy against dt, log-log, with the
#                         fitted power laws and the points each fit dropped
load system("dirname '".ARG0."'")."/common.gp"

idx = dir."/plot_index.dat"
dat = dir."/plot_data.dat"
ser = dir."/energy_series.dat"
f = idx; @NEED
f = dat; @NEED
f = ser; @NEED

# One series per integrator: the one at T (-e "T=15"), by default the latest output time.
if (!exists("T")) T = -1
series = system(sprintf("awk '!/^#/ && NF >= 8 && $2 == \"energy\" && $3 == \"dt\" {v = $0; sub(/^[^\"]*\"/, \"\", v); sub(/\".*$/, \"\", v); if (!(v in seen)) {seen[v] = 1; order[++n] = v}; if (%g >= 0 ? $4 == %g : (!(v in bt) || $4 > bt[v])) {best[v] = $1; bt[v] = $4}} END {for (i = 1; i <= n; i++) if (order[i] in best) print best[order[i]]}' '%s' | tr '\\n' ' '", T, T, idx))
ns = words(series)
if (ns == 0) { print "energy.gp: no energy series on the dt axis in ".idx; exit status 1 }
array blk[ns]; array name[ns]; array ord[ns]; array lcon[ns]; array fx0[ns]; array fx1[ns]; array nu[ns]; array ndr[ns]
array trev[ns]
summary = ""
any_dropped = 0
do for [k = 1:ns] {
  blk[k] = int(word(series, k))
  name[k] = variant_of(idx, blk[k])
  trev[k] = trev_of(idx, blk[k])
  ord[k] = order_of(idx, blk[k])
  lcon[k] = logc_of(idx, blk[k])
  fx0[k] = col_min(dat, blk[k], 1)
  fx1[k] = col_max(dat, blk[k], 1)
  nu[k] = n_used(dat, blk[k])
  ndr[k] = n_dropped(dat, blk[k])
  any_dropped = any_dropped + ndr[k]
  summary = summary . sprintf("%s%s %s", (k > 1 ? ", " : ""), name[k], fmt_order(ord[k]))
}
T = trev[1]  # the same for every integrator (one study, one set of output times)

# ------------------------------------------------------------------ error against dt
stats dat using 1 nooutput
dlo = STATS_min; dhi = STATS_max
stats dat using 4 nooutput
elo = STATS_min; ehi = STATS_max

fig = "energy_dt"
canvas_w = 900; canvas_h = 680; @SIZE
set output dir."/".fig.".png"
set logscale xy
set xrange [dlo / 1.4 : dhi * 1.4]
set yrange [elo / 10 : ehi * 10]
set format y "10^{%L}"
set format x "%g"
eval "set xtics ".level_tics(dat)
set xlabel "time step dt   (time units; one revolution lasts 4π / f_0)"
set ylabel "max_{t ≤ T} |H(t) - H(0)| / available energy   (dimensionless)"
set title sprintf("Largest energy error over T = %s against the time step (reference case, HPM)", fmt_rev(T)) font ",12"
set key bottom right Left reverse
fitline(k, x) = isnan(ord[k]) ? 1/0 : exp(lcon[k]) * x ** ord[k]
caption = sprintf("Largest relative energy error over T = %s against dt for each integrator (reference case, HPM, no tracers). Filled symbols: points the least-squares fit used;%s lines: the fitted power laws |e| = C dt^p, slopes: %s.", fmt_rev(T), (any_dropped > 0 ? " open: dropped;" : ""), summary)
@CAPTION
@CAPTION_MARGIN
plot \
  for [k = 1:ns] dat index blk[k] using 1:($5 == 1 ? $4 : 1/0) with points pt 7 ps 1.4 lc rgb colour[k] \
      title fit_title(name[k], ord[k], nu[k], nu[k] + ndr[k]) noenhanced, \
  for [k = 1:ns] dat index blk[k] using 1:($5 == 0 ? $4 : 1/0) with points pt 6 ps 1.6 lw 1.5 lc rgb colour[k] notitle, \
  for [k = 1:ns] [x = fx0[k] : fx1[k]] '+' using (x):(fitline(k, x)) with lines lw 1.6 lc rgb colour[k] notitle, \
  NaN with lines lw 1.6 lc rgb "black" title "lines: least-squares fits |e| = C dt^p", \
  NaN with points pt 6 ps 1.6 lw 1.5 lc rgb "black" title (any_dropped > 0 ? "open symbols: dropped by the fit" : "")
unset output
unset label 99
reset

# ------------------------------------------------------------------ error against time
load system("dirname '".ARG0."'")."/common.gp"
# Blocks of energy_series.dat per integrator, with their dt, in file order.
blocks_of(v) = system(sprintf("awk '/^# index [0-9]+: / {b = $3; sub(/:/, \"\", b); lab = $0; sub(/^# index [0-9]+: /, \"\", lab); split(lab, w, \" \"); if (w[1] == \"%s\") print b}' '%s' | tr '\\n' ' '", v, ser))
dt_of_block(b) = system(sprintf("awk '/^# index %d: / {if (match($0, /dt=[^ ]*/)) print substr($0, RSTART + 3, RLENGTH - 3)}' '%s'", b, ser))

ncol = ns > 1 ? 2 : 1
nrow = int((ns + 1) / 2)
fig = "energy_time"
canvas_w = 1000; canvas_h = 300 * nrow + 110; @SIZE
set output dir."/".fig.".png"
caption = sprintf("Relative energy error |H(t) - H(0)| / available energy against time over T = %s, one panel per integrator, one curve per time step (log scale; each series thinned to about 2000 points, keeping the largest error of each bin). A flat envelope means a bounded error, a rising one a secular drift; halving dt lowers the curve by 2^p. Fitted orders in dt of the largest error: %s.", fmt_rev(T), summary)
caption_width = 150
@WRAP
cap_h = (n_lines * caption_px + caption_bottom_px + 4) / canvas_h
set multiplot layout nrow, ncol title "Energy error against time for each integrator (reference case, HPM)" font ",12" \
    margins 0.12, 0.98, cap_h + 0.07, 1 - 75.0 / (300 * nrow + 110) spacing 0.12, 0.13
set logscale y
set format y "10^{%L}"
set xrange [0 : T]
set key bottom right Left reverse font ",9" samplen 1.5 maxrows 2 opaque
do for [k = 1:ns] {
  if (k > ns - ncol) { set xlabel "time (revolutions of the plane)" } else { unset xlabel }
  if (k % ncol == 1 || ncol == 1) { set ylabel "|H(t) - H(0)| / available energy" font ",10" } else { unset ylabel }
  set title sprintf("%s (fitted order of the max: %s)", name[k], isnan(ord[k]) ? "not asymptotic" : sprintf("%.2f", ord[k])) font ",11" noenhanced
  bl = blocks_of(name[k])
  nb = words(bl)
  if (k == ns) { @CAPTION }
  if (nb > 0) {
    plot for [j = 1:nb] ser index int(word(bl, j)) using 2:(abs($3) > 0 ? abs($3) : 1/0) with lines lw 1.0 lc rgb colour[j] \
         title sprintf("dt = %s", dt_of_block(int(word(bl, j))))
  } else {
    plot NaN notitle
  }
}
unset multiplot
unset output
