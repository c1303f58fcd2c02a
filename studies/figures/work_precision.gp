# The work-precision figure: the circulation error |e_M| against the cost of
# reaching T, log-log, one curve per particle count N, the points labelled by M; one panel per
# output time (at most two: the first and the last).
#   gnuplot -e "dir='reports/resolution'" studies/figures/work_precision.gp
# (resolution.gp loads it when dir holds work_precision.dat). Reads dir/work_precision.dat
# (written by kelvin study with [work_precision]: a `# times t1 t2 ...` line, then one block per
# N, rows `M n_particles cost_T1 abs_error_T1 cost_T2 abs_error_T2 ...`) and, for the caption,
# the thread count from its provenance lines. Writes dir/work_precision.png and its caption .txt.
load system("dirname '".ARG0."'")."/common.gp"
wp = dir."/work_precision.dat"
f = wp; @NEED

times = system(sprintf("awk '/^# times/ {for (i = 3; i <= NF; i++) printf \"%%s \", $i; exit}' '%s'", wp))
nT_all = words(times)
if (nT_all == 0) { print "work_precision.gp: no '# times' line in ".wp; exit status 1 }
# Panels: the first output time, and the last when there are two or more.
nP = nT_all > 1 ? 2 : 1
array tcol[2]; array tval[2]
tcol[1] = 1; tval[1] = real(word(times, 1))
if (nP == 2) { tcol[2] = nT_all; tval[2] = real(word(times, nT_all)) }
# Blocks: N of block i (from "# index i: N <N> ...").
blocks = system(sprintf("awk '/^# index/ {print $5}' '%s' | tr '\\n' ' '", wp))
nb = words(blocks)
if (nb == 0) { print "work_precision.gp: no data blocks in ".wp; exit status 1 }
threads = system(sprintf("awk '/^# threads:/ {print $3; exit}' '%s'", wp))
if (threads eq "") threads = "?"
# Columns of output time k: cost 3 + 2 (k - 1), error 4 + 2 (k - 1).
ccol(k) = 3 + 2 * (k - 1)
ecol(k) = 4 + 2 * (k - 1)
# Extremes of a column over positive, finite values (all blocks).
col_ext(c, big) = real(system(sprintf("awk '!/^#/ && NF > %d && $%d != \"nan\" && $%d > 0 {if (m == \"\" || (%d ? $%d > m : $%d < m)) m = $%d} END {print (m == \"\" ? 1 : m)}' '%s'", c - 1, c, c, big, c, c, c, wp)))
Mlist = system(sprintf("awk '!/^#/ && NF >= 4 {print $1}' '%s' | sort -g -u | paste -s -d, - | sed 's/,/, /g'", wp))

# Cheapest (N, M) per target at the first output time, for the caption.
cheapest(target, k) = system(sprintf("awk -v t=%g '/^# index/ {n = $5} !/^#/ && NF >= %d && $%d != \"nan\" && $%d <= t && (c == \"\" || $%d < c) {c = $%d; best = sprintf(\"N = %%s^2, M = %%s (%%.3g s)\", n, $1, $%d)} END {print (best == \"\" ? \"none\" : best)}' '%s'", target, ecol(k), ecol(k), ecol(k), ccol(k), ccol(k), ccol(k), wp))

fig = "work_precision"
canvas_w = (nP == 2 ? 1400 : 900); canvas_h = 720; @SIZE
set output dir."/".fig.".png"
caption = sprintf("Work-precision: relative circulation error |e_M| of the tracer loop at T against the cost of reaching T (wall seconds of the time-stepping loop on %s thread(s), measured on a run with N^2 particles and a ring of exactly M tracers over a short timing run and scaled to the steps to T), one curve per particle count N (HPM grid N/4, 16 particles per cell, Strang dt = 0.01), points labelled by M = %s. The leftmost point at or below a target error reaches it most cheaply; at T = %g: |e_M| <= 1e-4: %s; 1e-5: %s; 1e-6: %s. But |e_M| is the circulation defect of the loop in the flow each N resolves, not the error of that flow (a coarse N smooths the vortices, the loop deforms less): choose N for the flow first, then M along its curve. Wall times from a shared machine: differences of tens of percent are noise.", \
                  threads, Mlist, tval[1], cheapest(1e-4, tcol[1]), cheapest(1e-5, tcol[1]), cheapest(1e-6, tcol[1]))
caption_width = (nP == 2 ? 200 : 130)
@CAPTION
bottom = (caption_bottom_px + n_lines * caption_px + 62.0) / canvas_h
set multiplot
set logscale xy
set format x "10^{%L}"
set format y "10^{%L}"
set xlabel "cost to reach T: wall-clock time [s]"
set ylabel "|e_M| = |C_M(T) - C_M(0)| / |C_M(0)|   (dimensionless)"
# Top left: the cheap, accurate corner (bottom left) holds the coarsest N's points.
set key top left Left reverse maxcols 1 font ",9.5"
do for [p = 1:nP] {
  k = tcol[p]
  xlo = col_ext(ccol(k), 0); xhi = col_ext(ccol(k), 1)
  ylo = col_ext(ecol(k), 0); yhi = col_ext(ecol(k), 1)
  set xrange [xlo / 2.5 : xhi * 2.5]
  set yrange [ylo / 5 : yhi * 30]
  set lmargin at screen (p - 1.0) / nP + (nP == 2 ? 0.065 : 0.1)
  set rmargin at screen (p * 1.0) / nP - 0.015
  set bmargin at screen bottom
  set tmargin at screen 0.885
  set title sprintf("T = %s", fmt_rev(tval[p])) font ",12"
  if (p == 1) { set label 98 "Error against cost, per particle count N and loop resolution M (reference case, HPM, Strang)" at screen 0.5, screen 0.965 center font ",12.5" } else { unset label 98 }
  if (p > 1) { unset label 99 }
  plot \
    for [i = 0:nb - 1] wp index i using ccol(k):(column(ecol(k)) > 0 ? column(ecol(k)) : 1/0) with linespoints pt 7 ps 1.2 lw 1.4 lc rgb colour[i % 8 + 1] \
        title sprintf("N = %s (%d particles)", word(blocks, i + 1), int(real(word(blocks, i + 1)) ** 2)), \
    for [i = 0:nb - 1] wp index i using ccol(k):(column(ecol(k)) > 0 ? column(ecol(k)) : 1/0):(sprintf("%d", int($1))) with labels offset char 0.4, char 0.7 left font ",8" tc rgb colour[i % 8 + 1] notitle
}
unset multiplot
unset output
