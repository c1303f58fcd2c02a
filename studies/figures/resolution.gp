# Figures of the resolution study: does second order in M survive coarse
# particle resolution? Circulation orders in M for each N = 32^2 ... 512^2 (HPM grid N/4, 16
# particles per cell, alpha = 2 dx) at T = 3 and 6 revolutions.
#   gnuplot -e "dir='reports/resolution'" studies/figures/resolution.gp [-e "T=3"]
# Reads dir/fits.csv (order, ci_low, ci_high and status of each series circulation[N=..] on the M
# axis), dir/plot_index.dat and dir/plot_data.dat (the e_M series), and, when present,
# dir/convergence.json for the expected order and its tolerance (else 2 and 0.2, as in
# studies/resolution.toml). Writes into dir, each with its one-line caption .txt:
#   resolution_order.png   the fitted order in M with its 95% CI against N, one series per output
#                          time, the expected order as a line in its tolerance band; a fit that
#                          is not asymptotic is a triangle at the bottom, a disordered case
#                          (every point excluded, fits.csv status "excluded") a cross there,
#                          its "disordered at t = ..." in the caption
#   resolution_errors.png  |e_M| against M for every N at T (default 3; the earliest output time
#                          when there is no series at T, named in the title), log-log, fits,
#                          dropped points open, disordered runs as crosses (never fitted),
#                          slope -2 guide
#   work_precision.png     |e_M| against the cost of reaching T, one curve per N, points labelled
#                          by M (studies/figures/work_precision.gp, when dir/work_precision.dat exists)
load system("dirname '".ARG0."'")."/common.gp"
if (!exists("T")) T = 3

fits = dir."/fits.csv"
idx = dir."/plot_index.dat"
dat = dir."/plot_data.dat"
f = fits; @NEED
f = idx; @NEED
f = dat; @NEED
json = dir."/convergence.json"

# Expected order and tolerance of the circulation series (first circulation series in the JSON).
json_num(key, dflt) = file_exists(json) ? \
    real(system(sprintf("awk -v d=%g 'match($0, /\"%s\": *[-+0-9.eE]+/) {s = substr($0, RSTART, RLENGTH); sub(/^[^:]*: */, \"\", s); print s; found = 1; exit} END {if (!found) print d}' '%s'", dflt, key, json))) : dflt
p_exp = json_num("p_expected", 2.0)
p_tol = json_num("p_tolerance", 0.2)

# Rows of fits.csv for circulation[N=..] on the M axis: N t order ci_low ci_high asymptotic(0/1)
# n_used n_total excluded(0/1); order and CI are 0 when the fit is not asymptotic, the CI is the
# order when the file gives none; excluded = 1 when every point was excluded (a disordered case).
ROWS = "awk -F, '!/^#/ && $1 ~ /^circulation\\[N=[0-9]+\\]$/ && $2 == \"M\" {n = $1; sub(/^.*N=/, \"\", n); sub(/\\].*$/, \"\", n); a = ($11 == \"asymptotic\" && $4 != \"\"); lo = ($6 != \"\" ? $6 : $4); hi = ($7 != \"\" ? $7 : $4); print n, $3, (a ? $4 : 0), (a ? lo : 0), (a ? hi : 0), a, $9, $9 + $10, ($11 == \"excluded\")}' '".fits."'"
nrows = int(system(ROWS." | wc -l"))
if (nrows == 0) { print "resolution.gp: no circulation[N=...] fits on the M axis in ".fits; exit status 1 }
Tlist = system(ROWS." | awk '{print $2}' | sort -g -u | tr '\\n' ' '")
nT = words(Tlist)
Nlist = system(ROWS." | awk '{print $1}' | sort -g -u | tr '\\n' ' '")
Nlo = real(word(Nlist, 1)); Nhi = real(word(Nlist, words(Nlist)))
n_notasym = int(system(ROWS." | awk '$6 == 0 && $9 == 0 {k++} END {print k + 0}'"))
n_excl = int(system(ROWS." | awk '$9 == 1 {k++} END {print k + 0}'"))
# "N=512: disordered at t = 2.5 revolutions (...)" for every variant with an excluded point, from
# plot_data.dat's "# excluded" lines and plot_index.dat's variant names.
excl_all = system(sprintf("awk 'FNR == NR {if (!/^#/ && NF >= 8) {v = $0; sub(/^[^\"]*\"/, \"\", v); sub(/\".*$/, \"\", v); var[$1 + 0] = v}; next} /^# index/ {b = $3 + 0} /^# excluded / {r = $0; sub(/^# excluded [^:]*: /, \"\", r); if (!(var[b] in seen)) {seen[var[b]] = 1; s = s (s == \"\" ? \"\" : \"; \") var[b] \": \" r}} END {print s}' '%s' '%s'", idx, dat))
# y range: the orders and CIs of the asymptotic fits and the tolerance band; CIs wider than 1.5
# around the band are clipped at the frame (the caption says so).
ymin_d = real(system(ROWS." | awk -v e=".sprintf("%.17g", p_exp - p_tol)." 'BEGIN {m = e} $6 == 1 && $4 < m {m = $4} END {print m}'"))
ymax_d = real(system(ROWS." | awk -v e=".sprintf("%.17g", p_exp + p_tol)." 'BEGIN {m = e} $6 == 1 && $5 > m {m = $5} END {print m}'"))
omin = real(system(ROWS." | awk -v e=".sprintf("%.17g", p_exp)." 'BEGIN {m = e} $6 == 1 && $3 < m {m = $3} END {print m}'"))
omax = real(system(ROWS." | awk -v e=".sprintf("%.17g", p_exp)." 'BEGIN {m = e} $6 == 1 && $3 > m {m = $3} END {print m}'"))
clip_lo = p_exp - p_tol - 1.5; clip_hi = p_exp + p_tol + 1.5
ylo = ymin_d < clip_lo ? (omin - 0.1 < clip_lo ? omin - 0.1 : clip_lo) : ymin_d
yhi = ymax_d > clip_hi ? (omax + 0.1 > clip_hi ? omax + 0.1 : clip_hi) : ymax_d
clipped = (ymin_d < ylo || ymax_d > yhi)
pad = (yhi - ylo) * 0.08
# Room at the bottom for the not-asymptotic markers, at the top for the legend.
ylo = ylo - pad * (n_notasym + n_excl > 0 ? 2.5 : 1)
yhi = yhi + pad + (yhi - ylo) * 0.32
y_na = ylo + pad * 0.9

# Per output time k: the rows, the x offset (a factor, so the error bars of the times do not
# overlap) and a caption summary.
rows_at(t) = "< ".ROWS." | awk '$2 == ".sprintf("%.17g", t)."'"
xoff(k) = 1.1 ** (k - (nT + 1) / 2.0)
summary_at(t) = system(ROWS." | awk '$2 == ".sprintf("%.17g", t)." {s = s (s == \"\" ? \"\" : \", \") \"N=\" $1 \" \" ($6 ? sprintf(\"%.2f [%.2f, %.2f]\", $3, $4, $5) : ($9 ? \"disordered\" : \"not asymptotic\"))} END {print s}'")
summary = ""
do for [k = 1:nT] { summary = summary . sprintf("%sT = %s rev: %s", (k > 1 ? "; " : ""), word(Tlist, k), summary_at(real(word(Tlist, k)))) }

Mmin = system(sprintf("awk '!/^#/ && NF >= 6 {print $1}' '%s' | sort -g | head -1", dat))
Mmax = system(sprintf("awk '!/^#/ && NF >= 6 {print $1}' '%s' | sort -g | tail -1", dat))

fig = "resolution_order"
canvas_w = 900; canvas_h = 680; @SIZE
set output dir."/".fig.".png"
set logscale x 2
set xrange [Nlo / 1.4 : Nhi * 1.4]
set yrange [ylo : yhi]
set format x "%g"
set format y "%.1f"
Ntics = "("
do for [w in Nlist] { Ntics = Ntics . (Ntics eq "(" ? "" : ", ") . w }
eval "set xtics ".Ntics.")"
set xlabel "particles per side N   (N^2 particles; HPM grid N/4, 16 per cell, α = 2 dx)"
set ylabel "fitted order p in M of |e_M| = C M^{-p}   (dimensionless)"
set title "Circulation order in M against particle resolution (reference case, HPM, Strang)" font ",12"
set key top left Left reverse maxcols 1
set object 1 rectangle from graph 0, first p_exp - p_tol to graph 1, first p_exp + p_tol behind fillcolor rgb "#ececec" fillstyle solid 1.0 noborder
caption = sprintf("Fitted order p of the relative circulation error |e_M| in the loop resolution M (M = %s ... %s tracers, sub-sampled from one ring; fits over the asymptotic window, 95%% confidence intervals from Student t as error bars) against the particles per side N, one series per output time (shifted sideways for legibility). Dashed: the expected order %g; grey: its tolerance ± %g.%s%s%s Orders: %s.", \
                  Mmin, Mmax, p_exp, p_tol, \
                  n_notasym > 0 ? " Triangles at the bottom: fits that are not asymptotic (no order)." : "", \
                  n_excl > 0 ? sprintf(" Crosses at the bottom: disordered cases, excluded from every fit (%s).", excl_all) : "", \
                  clipped ? " Confidence intervals beyond the frame are clipped." : "", summary)
caption_width = 130
@CAPTION
@CAPTION_MARGIN
plot \
  NaN with boxes fillstyle solid 1.0 noborder lc rgb "#ececec" title sprintf("tolerance band %g ± %g", p_exp, p_tol), \
  p_exp with lines dt 2 lw 1.6 lc rgb "#333333" title sprintf("expected order %g (the paper's claim)", p_exp), \
  for [k = 1:nT] rows_at(real(word(Tlist, k))) using ($1 * xoff(k)):($6 == 1 ? $3 : 1/0):4:5 with yerrorbars pt 7 ps 1.4 lw 1.4 lc rgb colour[k] \
      title sprintf("T = %s: fitted order, 95%% CI", fmt_rev(real(word(Tlist, k)))), \
  for [k = 1:nT] rows_at(real(word(Tlist, k))) using ($1 * xoff(k)):($6 == 1 ? $3 : 1/0) with lines dt 3 lw 1.0 lc rgb colour[k] notitle, \
  for [k = 1:nT] rows_at(real(word(Tlist, k))) using ($1 * xoff(k)):($6 == 0 && $9 == 0 ? y_na : 1/0) with points pt 10 ps 1.8 lw 1.5 lc rgb colour[k] notitle, \
  for [k = 1:nT] rows_at(real(word(Tlist, k))) using ($1 * xoff(k)):($9 == 1 ? y_na : 1/0) with points pt 2 ps 2.0 lw 2 lc rgb colour[k] notitle, \
  NaN with points pt 10 ps 1.8 lw 1.5 lc rgb "black" title (n_notasym > 0 ? "at the bottom: fit not asymptotic (no order)" : ""), \
  NaN with points pt 2 ps 2.0 lw 2 lc rgb "black" title (n_excl > 0 ? "crosses at the bottom: disordered, excluded from every fit" : "")
unset output
unset label 99
unset object 1
reset

# ------------------------------------------------------------------ |e_M| against M per N at T
load system("dirname '".ARG0."'")."/common.gp"
T_req = T
has_T = int(system(sprintf("awk '!/^#/ && NF >= 8 && $2 == \"circulation\" && $3 == \"M\" && $4 == %.17g {k++} END {print k + 0}' '%s'", T, idx)))
if (!has_T) { T = real(system(sprintf("awk '!/^#/ && NF >= 8 && $2 == \"circulation\" && $3 == \"M\" {if (t == \"\" || $4 < t) t = $4} END {print (t == \"\" ? -1 : t)}' '%s'", idx))) }
if (T < 0) { print "resolution.gp: no circulation series on the M axis in ".idx; exit status 1 }
# Blocks at T, in the order of N.
series = system(sprintf("awk '!/^#/ && NF >= 8 && $2 == \"circulation\" && $3 == \"M\" && $4 == %.17g {v = $0; sub(/^[^\"]*\"N=/, \"\", v); sub(/\".*$/, \"\", v); print v + 0, $1}' '%s' | sort -g | awk '{print $2}' | tr '\\n' ' '", T, idx))
ns = words(series)
array blk[ns]; array name[ns]; array ord[ns]; array lcon[ns]; array fx0[ns]; array fx1[ns]; array nu[ns]; array ndr[ns]; array nx[ns]
summary = ""
any_dropped = 0
any_excl = 0
excl_note = ""
n_fit = 0
blist = ""
do for [k = 1:ns] {
  blk[k] = int(word(series, k))
  blist = blist . sprintf(" %d", blk[k])
  name[k] = variant_of(idx, blk[k])
  ord[k] = order_of(idx, blk[k])
  lcon[k] = logc_of(idx, blk[k])
  fx0[k] = col_min(dat, blk[k], 1)
  fx1[k] = col_max(dat, blk[k], 1)
  nu[k] = n_used(dat, blk[k])
  nx[k] = n_excluded(dat, blk[k])
  ndr[k] = n_dropped(dat, blk[k]) - nx[k]
  any_dropped = any_dropped + ndr[k]
  any_excl = any_excl + nx[k]
  if (nx[k] > 0) { excl_note = excl_note . sprintf("%s%s: %s", (excl_note eq "" ? "" : "; "), name[k], excluded_reason(dat, blk[k])) }
  n_fit = n_fit + !isnan(ord[k])
  summary = summary . sprintf("%s%s %s", (k > 1 ? ", " : ""), name[k], nx[k] > 0 && nu[k] == 0 ? "disordered" : isnan(ord[k]) ? "not asymptotic" : sprintf("%.2f", ord[k]))
}
# Ranges over the positive errors of these blocks.
blocks_ext(L, c, big) = real(system(sprintf("awk -v L='%s' 'BEGIN {n = split(L, w, \" \"); for (i = 1; i <= n; i++) want[w[i]] = 1} /^# index/ {b = $3 + 0} !/^#/ && NF >= 6 && (b in want) && $%d > 0 {if (m == \"\" || (%d ? $%d > m : $%d < m)) m = $%d} END {print (m == \"\" ? 1 : m)}' '%s'", L, c, big, c, c, c, dat)))
Mlo = blocks_ext(blist, 1, 0); Mhi = blocks_ext(blist, 1, 1)
elo = blocks_ext(blist, 4, 0); ehi = blocks_ext(blist, 4, 1)
# Slope -2 guide: a factor 4 below the smallest error at the coarsest M.
g_e = real(system(sprintf("awk -v L='%s' -v M=%.17g 'BEGIN {n = split(L, w, \" \"); for (i = 1; i <= n; i++) want[w[i]] = 1} /^# index/ {b = $3 + 0} !/^#/ && NF >= 6 && (b in want) && $1 == M && $4 > 0 {if (m == \"\" || $4 < m) m = $4} END {print (m == \"\" ? 1 : m)}' '%s'", blist, Mlo, dat)))
guide(x) = (g_e / 4) * (x / Mlo) ** -2
g_lo = g_e / 4 * (Mhi / Mlo) ** -2
if (g_lo < elo) { elo = g_lo }

fig = "resolution_errors"
canvas_w = 900; canvas_h = 720; @SIZE
set output dir."/".fig.".png"
set logscale xy
set xrange [Mlo / 1.35 : Mhi * 1.35]
set format y "10^{%L}"
eval "set xtics ".level_tics(dat)
set xlabel "loop resolution M (tracers on the loop)"
set ylabel "|e_M| = |C_M(T) - C_M(0)| / |C_M(0)|   (dimensionless)"
set title sprintf("Circulation error against loop resolution for each particle count N, T = %s%s", fmt_rev(T), \
                  has_T ? "" : sprintf(" (no series at T = %g)", T_req)) font ",12"
set key top right Left reverse maxcols 1
fitline(k, x) = isnan(ord[k]) ? 1/0 : exp(lcon[k]) * (1.0 / x) ** ord[k]
caption = sprintf("Relative circulation error |e_M| of the tracer loop against its resolution M at T = %s for each particle count N^2 (HPM grid N/4, 16 particles per cell, α = 2 dx, Strang dt = 0.01). Filled symbols: points the least-squares fit used;%s solid lines: the fitted power laws |e| = C M^-p where asymptotic; dashed: slope -2.%s Fitted orders: %s.", \
                  fmt_rev(T), (any_dropped > 0 ? " open: dropped;" : ""), \
                  any_excl > 0 ? sprintf(" Crosses: disordered runs, excluded from every fit (%s).", excl_note) : "", summary)
caption_width = 130
@CAPTION
@CAPTION_MARGIN
# Head room above the data for the legend (inside, top right), as in pv.gp.
nkey = ns + (n_fit > 0) + 1 + (any_dropped > 0) + (any_excl > 0)
plot_px = canvas_h - 55.0 - (caption_bottom_px + n_lines * caption_px + 62.0); key_px = 17.5
span = (log10(ehi / elo) > 1 ? log10(ehi / elo) : 1) + log10(3.0) + 0.15
set yrange [elo / 3 : elo / 3 * 10 ** (span * plot_px / (plot_px - nkey * key_px - 20))]
plot \
  for [k = 1:ns] dat index blk[k] using 1:($5 == 1 && $4 > 0 ? $4 : 1/0) with points pt 7 ps 1.4 lc rgb colour[k] \
      title (nx[k] > 0 && nu[k] == 0 ? sprintf("N = %s: disordered (not fitted)", name[k][3:]) : fit_title(sprintf("N = %s", name[k][3:]), ord[k], nu[k], nu[k] + ndr[k] + nx[k])), \
  for [k = 1:ns] dat index blk[k] using 1:($5 == 0 && $7 != 1 && $4 > 0 ? $4 : 1/0) with points pt 6 ps 1.6 lw 1.5 lc rgb colour[k] notitle, \
  for [k = 1:ns] dat index blk[k] using 1:($7 == 1 && $4 > 0 ? $4 : 1/0) with points pt 2 ps 2.0 lw 2 lc rgb colour[k] notitle, \
  for [k = 1:ns] dat index blk[k] using 1:($1 >= fx0[k] && $1 <= fx1[k] ? fitline(k, $1) : 1/0) with lines lw 1.6 lc rgb colour[k] notitle, \
  NaN with lines lw 1.6 lc rgb "black" title (n_fit > 0 ? "lines: least-squares fits |e| = C M^{-p}" : ""), \
  guide(x) with lines dt 2 lw 1.4 lc rgb "#555555" title "slope -2 guide (second order)", \
  NaN with points pt 6 ps 1.6 lw 1.5 lc rgb "black" title (any_dropped > 0 ? "open symbols: dropped by the fit" : ""), \
  NaN with points pt 2 ps 2.0 lw 2 lc rgb "black" title (any_excl > 0 ? "crosses: disordered run, excluded from every fit" : "")
unset output

# ------------------------------------------------------------------ work precision
# With [work_precision] in the study file, the study also wrote work_precision.dat.
reset
# (Not `load` inside an if block: gnuplot refuses the loaded script's one-line ifs there.)
if (!file_exists(dir."/work_precision.dat")) { exit }
load system("dirname '".ARG0."'")."/work_precision.gp"
