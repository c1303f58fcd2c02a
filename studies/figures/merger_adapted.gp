# Figure of the merger study: uniform against adapted loops (docs/method.md section 5.2),
# |e_M| against M of the central and the spectral sum for every variant, one panel per T.
#   gnuplot -e "dir='reports/merger'" studies/figures/merger_adapted.gp
# Reads dir/plot_index.dat and dir/plot_data.dat. Writes dir/adapted_convergence.png and its
# caption .txt. Every point is drawn (used or dropped by the fits; at T = 15 all are excluded
# when the run is disordered, which the caption says).
reset  # quadrature.gp, loaded before this by merger.gp, leaves log scales and ranges set
load system("dirname '".ARG0."'")."/common.gp"
idx = dir."/plot_index.dat"
dat = dir."/plot_data.dat"
f = idx; @NEED
f = dat; @NEED
aquads = "circulation circulation_spectral"
aqname = "central spectral"
avars = system(sprintf("awk '!/^#/ && NF >= 8 && $2 == \"circulation\" && $3 == \"M\" {v = $5; gsub(/\"/, \"\", v); if (!(v in s)) {s[v] = 1; printf \"%%s \", v}}' '%s'", idx))
atimes = system(sprintf("awk '!/^#/ && NF >= 8 && $2 == \"circulation\" && $3 == \"M\" {print $4}' '%s' | sort -g -u | tr '\\n' ' '", idx))
ant = words(atimes)
anv = words(avars)
if (ant == 0 || anv == 0) { print "merger_adapted.gp: no circulation series on the M axis in ".idx; exit status 1 }
ablk(q, T, v) = int(system(sprintf("awk '!/^#/ && $2 == \"%s\" && $3 == \"M\" && $4 == %s && $5 == \"\\\"%s\\\"\" {print $1; exit}' '%s'", q, T, v, idx)))
aexcl = system(sprintf("awk '/^# excluded/ {sub(/^# excluded [0-9]*: /, \"\"); print; exit}' '%s'", dat))
stats dat using 1 nooutput
aMlo = STATS_min; aMhi = STATS_max
stats dat using 4 nooutput
aelo = STATS_min; aehi = STATS_max
if (aelo < 1e-16) aelo = 1e-16
fig = "adapted_convergence"
canvas_w = 420 * ant + 80; canvas_h = 620; @SIZE
set output dir."/".fig.".png"
caption = "Uniform against adapted loops (docs/method.md section 5.2) on the merger case: |e_M| against the loop resolution M of the central sum (filled circles, solid) and the spectral sum (open squares, dashed), one colour per variant (".avars."), every point drawn. " . (strlen(aexcl) > 0 ? "Points excluded from the fits: ".aexcl."." : "")
caption_width = int(canvas_w / 7.2)
@CAPTION
set multiplot layout 1, ant
set logscale xy
set xrange [aMlo / 1.35 : aMhi * 1.35]
set yrange [aelo / 8 : aehi * 3]
set format y "10^{%L}"
set xlabel "loop resolution M"
set ylabel "|e_M|"
set key bottom left noenhanced font ",8"
set bmargin 12
do for [j = 1:ant] {
  T = word(atimes, j)
  set title sprintf("T = %s revolutions", T) font ",12"
  array AB[anv * 2]
  do for [v = 1:anv] { do for [k = 1:2] { AB[(v - 1) * 2 + k] = ablk(word(aquads, k), T, word(avars, v)) } }
  plot \
    for [v = 1:anv] dat index AB[(v - 1) * 2 + 1] using 1:4 with linespoints pt 7 ps 1.0 lw 1.2 lc rgb colour[v] \
        title word(avars, v)." central", \
    for [v = 1:anv] dat index AB[(v - 1) * 2 + 2] using 1:4 with linespoints pt 4 ps 1.0 lw 1.2 dt 2 lc rgb colour[v] \
        title word(avars, v)." spectral"
}
unset multiplot
unset output
