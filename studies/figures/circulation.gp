# Figures of the circulation study (paper Figs. 5.1 and 5.2, reproduced on the reference case).
#   gnuplot -e "dir='reports/circulation'" studies/figures/circulation.gp
# Reads dir/plot_index.dat and dir/plot_data.dat (the convergence series of e_M in M) and, for
# the loop figure, dir/snapshots/snapshot_<T>_pv.dat, _ring0_loop.dat and _ring0_interior.dat
# (the snapshot text files of solver/snapshot_io.hpp). Writes into dir:
#   circulation_convergence.png/.txt  |e_M| against M at each T, fits, slope -2 guide (Fig. 5.2)
#   circulation_loop.png/.txt         the loop at T = 15 (or the latest snapshot) over the PV
#                                     field, interior shaded, folded into the box (Fig. 5.1)
#   quadrature_convergence.png/.txt   |e_M| against M for the four loop quadratures (quadrature.gp)
# Optional: -e "tag='6'" picks the snapshot snapshot_6_*.
load system("dirname '".ARG0."'")."/common.gp"

idx = dir."/plot_index.dat"
dat = dir."/plot_data.dat"
f = idx; @NEED
f = dat; @NEED

# ------------------------------------------------------------------ Fig. 5.2: e_M against M
series = index_field(idx, '$2 == "circulation" && $3 == "M"', 1)
ns = words(series)
if (ns == 0) { print "circulation.gp: no circulation series on the M axis in ".idx; exit status 1 }

# Ranges from the data (all points, used or not).
stats dat using 1 nooutput
Mlo = STATS_min; Mhi = STATS_max
stats dat using 4 nooutput
elo = STATS_min; ehi = STATS_max

fig = "circulation_convergence"
set output dir."/".fig.".png"
canvas_w = 900; canvas_h = 700; @SIZE
set logscale xy
set xrange [Mlo / 1.35 : Mhi * 1.35]
set yrange [elo / 8 : ehi * 3]
set format y "10^{%L}"
eval "set xtics ".level_tics(dat)
set xlabel "loop resolution M (tracers on the loop)"
set ylabel "|e_M| = |C_M(T) - C_M(0)| / |C_M(0)|   (dimensionless)"
set title "Circulation error against loop resolution (reference case, HPM, Strang)" font ",12"
set key bottom left Left reverse

# Per series: block index, T, fitted order and constant, the M range of the used points.
array blk[ns]; array trev[ns]; array ord[ns]; array lcon[ns]; array fx0[ns]; array fx1[ns]; array nu[ns]; array ndr[ns]
summary = ""
any_dropped = 0
do for [k = 1:ns] {
  blk[k] = int(word(series, k))
  trev[k] = trev_of(idx, blk[k])
  ord[k] = order_of(idx, blk[k])
  lcon[k] = logc_of(idx, blk[k])
  fx0[k] = col_min(dat, blk[k], 1)
  fx1[k] = col_max(dat, blk[k], 1)
  nu[k] = n_used(dat, blk[k])
  ndr[k] = n_dropped(dat, blk[k])
  any_dropped = any_dropped + ndr[k]
  summary = summary . sprintf("%sT = %g rev: %s (%d of %d points used)", (k > 1 ? "; " : ""), trev[k], \
                              fmt_order(ord[k]), nu[k], nu[k] + ndr[k])
}
# Slope -2 guide: a factor 4 below the first series at its coarsest used M.
g_M = fx0[1]
g_e = real(system(sprintf("awk '/^# index/ {b = $3 + 0} !/^#/ && NF >= 6 && b == %d && $1 == %s {print $4}' '%s'", blk[1], sprintf("%.17g", g_M), dat)))
guide(x) = (g_e / 4) * (x / g_M) ** -2
fitline(k, x) = isnan(ord[k]) ? 1/0 : exp(lcon[k]) * (1.0 / x) ** ord[k]

caption = "Figure 5.2 analogue. Relative circulation error |e_M| of the tracer loop against its resolution M (one ring of the finest M sub-sampled), at T revolutions. Filled symbols: points the least-squares fit used; " . (any_dropped > 0 ? "open symbols: points the fit dropped as pre-asymptotic or at round-off; " : "") . "lines: the fitted power laws |e| = C/M^p. Fitted orders: " . summary . "."
@CAPTION
@CAPTION_MARGIN
plot \
  for [k = 1:ns] dat index blk[k] using 1:($5 == 1 ? $4 : 1/0) with points pt 7 ps 1.4 lc rgb colour[(k - 1) % 8 + 1] \
      title sprintf("T = %g rev: fitted %s, %d of %d points used", trev[k], fmt_order(ord[k]), nu[k], nu[k] + ndr[k]), \
  for [k = 1:ns] dat index blk[k] using 1:($5 == 0 ? $4 : 1/0) with points pt 6 ps 1.6 lw 1.5 lc rgb colour[(k - 1) % 8 + 1] notitle, \
  for [k = 1:ns] [x = fx0[k] : fx1[k]] '+' using (x):(fitline(k, x)) with lines lw 1.6 lc rgb colour[(k - 1) % 8 + 1] notitle, \
  NaN with lines lw 1.6 lc rgb "black" title "lines: least-squares fits |e| = C M^{-p}", \
  [x = Mlo : Mhi] '+' using (x):(guide(x)) with lines dt 2 lw 1.4 lc rgb "#555555" title "slope -2 guide (second order)", \
  NaN with points pt 6 ps 1.6 lw 1.5 lc rgb "black" title (any_dropped > 0 ? "open symbols: dropped by the fit (pre-asymptotic)" : "")
unset output
unset label 99
reset

# ------------------------------------------------------------------ Fig. 5.1: the loop
load system("dirname '".ARG0."'")."/common.gp"
if (!exists("snapdir")) snapdir = dir."/snapshots"  # -e "snapdir='...'": a study with variants (merger.gp)
if (!exists("tag")) {
  tag = file_exists(snapdir."/snapshot_15_pv.dat") ? "15" : \
        system(sprintf("ls '%s' 2>/dev/null | sed -n 's/^snapshot_\\([0-9.eE+-]*\\)_pv\\.dat$/\\1/p' | sort -g | tail -1", snapdir))
}
pvf = snapdir."/snapshot_".tag."_pv.dat"
loopf = snapdir."/snapshot_".tag."_ring0_loop.dat"
intf = snapdir."/snapshot_".tag."_ring0_interior.dat"
if (tag eq "" || !file_exists(pvf) || !file_exists(loopf) || !file_exists(intf)) {
  print "circulation.gp: no snapshot text files in ".snapdir." (snapshot_<T>_pv.dat, _ring0_loop.dat, _ring0_interior.dat): the loop figure is skipped"
  exit status 1
}

# Box, grid, ring size and time from the headers.
hdr(f, key) = system(sprintf("sed -n 's/^# %s: //p' '%s' | head -1", key, f))
box = hdr(pvf, "box")   # [x0, x1] x [y0, y1]
bx0 = real(system(sprintf("echo '%s' | tr -d '[],x' | awk '{print $1}'", box)))
bx1 = real(system(sprintf("echo '%s' | tr -d '[],x' | awk '{print $2}'", box)))
by0 = real(system(sprintf("echo '%s' | tr -d '[],x' | awk '{print $3}'", box)))
by1 = real(system(sprintf("echo '%s' | tr -d '[],x' | awk '{print $4}'", box)))
ngrid = int(system(sprintf("awk '!/^#/ && NF == 3 {n++} END {print int(sqrt(n) - 1 + 0.5)}' '%s'", pvf)))
ringM = int(system(sprintf("sed -n 's/^# kelvin snapshot: ring 0, \\([0-9]*\\) tracers.*/\\1/p' '%s'", loopf)))
rev = hdr(pvf, "revolutions")
area = real(system(sprintf("sed -n 's/^# pieces: [0-9]*, total area \\([^ ]*\\).*/\\1/p' '%s'", intf)))
npieces = int(system(sprintf("sed -n 's/^# pieces: \\([0-9]*\\).*/\\1/p' '%s'", loopf)))
nint = int(system(sprintf("sed -n 's/^# pieces: \\([0-9]*\\),.*/\\1/p' '%s'", intf)))
# Colour range: the 0.5 and 99.5 percentiles of the grid PV (a few nodes in particle-free gaps
# of a fine snapshot grid have a tiny depth and a huge PV; they saturate the ends of the scale).
qlo = real(system(sprintf("awk '!/^#/ && NF == 3 {print $3}' '%s' | sort -g | awk '{a[NR] = $1} END {print a[int(NR * 0.005) + 1]}'", pvf)))
qhi = real(system(sprintf("awk '!/^#/ && NF == 3 {print $3}' '%s' | sort -g | awk '{a[NR] = $1} END {print a[int(NR * 0.995)]}'", pvf)))
stats pvf using 3 nooutput
qmin = STATS_min; qmax = STATS_max
clipped = (qmin < qlo || qmax > qhi)

fig = "circulation_loop"
canvas_w = 860; canvas_h = 760; @SIZE
W = 1.0 * canvas_w; H = 1.0 * canvas_h
set output dir."/".fig.".png"
plural(n, word) = sprintf("%d %s%s", n, word, n == 1 ? "" : "s")
caption = sprintf("Figure 5.1 analogue. The tracer loop (M = %d, black line) at T = %s revolutions, its interior shaded, over the potential vorticity q = (zeta + f0)/h of the particles gridded on %d x %d nodes (colour bands, thin contour lines). The loop is kept unwrapped and drawn folded into the periodic box (%s; interior in %s); its area is %.4f against pi = 3.1416 for the initial unit circle.%s", \
                  ringM, rev, ngrid, ngrid, plural(npieces, "piece"), plural(nint, "piece"), area, \
                  clipped ? sprintf(" Colour scale: the 0.5-99.5 percent range of the grid values (full range %.3g to %.3g).", qmin, qmax) : "")
caption_width = 125

# The same plot area in both layers: fixed margins, square in pixels.
pl = 0.12; pr = 0.76; pb = 0.19
pt = pb + (pr - pl) * W / H
set lmargin at screen pl
set rmargin at screen pr
set bmargin at screen pb
set tmargin at screen pt
set xrange [bx0 : bx1]
set yrange [by0 : by1]
set cbrange [qlo : qhi]
set xlabel "x   (length unit of the case)"
set ylabel "y   (length unit of the case)" offset -1, 0
set title sprintf("Tracer loop at T = %s revolutions (M = %d) over the potential vorticity", rev, ringM) font ",12"
set xtics out nomirror
set ytics out nomirror
unset grid
set border 15

# Contour lines of q, computed once into a table.
set contour base
set cntrparam levels incremental qlo, (qhi - qlo) / 12.0, qhi
unset surface
set view map
set table $contours
splot pvf using 1:2:3 with lines
unset table
unset contour
set surface

set multiplot
# Layer 1: the PV field as filled bands (12 colours) with its colour box.
set palette defined (0 "#2c115f", 1 "#3b528b", 2 "#21918c", 3 "#5ec962", 4 "#fde725") maxcolors 12
set colorbox vertical user origin screen pr + 0.03, screen pb size screen 0.03, screen pt - pb
set cblabel "potential vorticity q = (ζ + f_0) / h   (1 / (length × time))"
set pm3d map interpolate 0,0 corners2color mean
@CAPTION
splot pvf using 1:2:3 with pm3d notitle
unset label 99
# Layer 2: contours, the shaded interior and the loop, on the same axes.
unset pm3d
unset colorbox
unset title
set xlabel " "
set ylabel " "
set format x ""
set format y ""
unset key
plot $contours using 1:2 with lines lw 0.5 lc rgb "#40ffffff", \
     for [i = 0:nint - 1] intf index i using 1:2 with filledcurves closed fs transparent solid 0.5 noborder lc rgb "white", \
     loopf using 1:2 with lines lw 1.6 lc rgb "black"
unset multiplot
unset output

# ------------------------------------------------------------------ the four loop quadratures
# (docs/method.md section 5.1): the paper's first-order sum (4.5), the second-order central sum,
# fourth order and spectral, on the same tracers: quadrature_convergence.png (quadrature.gp).
reset
load system("dirname '".ARG0."'")."/quadrature.gp"
