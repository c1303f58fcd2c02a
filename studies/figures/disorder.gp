# Figure of the disorder runs (studies/disorder.toml, studies/figures/disorder.sh): three panels against
# t, a line per run (SPH per kernel, HPM): the particle-noise ratio E_noise / K (log), the RMS drift of
# the u-bar PV (log), the loop length over its initial length (log).
#   gnuplot -e "dir='reports/disorder'" studies/figures/disorder.gp
# Reads dir/disorder.dat (a block per run: t r pv_drift length_ratio); writes disorder.png and .txt.
here = system("dirname '".ARG0."'")
load here."/common.gp"
f = dir."/disorder.dat"; @NEED
set terminal pngcairo enhanced color size 1500,520 font font_name.",11" linewidth 1.3
set output dir."/disorder.png"
caption = "SPH (Wendland C2, M4, Gaussian truncated and C2-cut, hs = 1.3 dp) against HPM on the reference case: particle-noise ratio E_{noise}/K, u-bar PV drift and loop length against time"
set multiplot layout 1,3 title caption font ",11"
set xlabel "t [time units] (1 revolution = 2)"
set logscale y
set format y "10^{%L}"
set key bottom right
set ylabel "E_{noise} / K"
set arrow 1 from 0, 0.01 to 4, 0.01 nohead dt 2 lc rgb "#888888"
array name[5] = ["SPH Wendland C2", "SPH M4", "SPH Gaussian (truncated)", "SPH Gaussian (C2 cut)", "HPM"]
plot for [i=0:4] f index i using 1:2 with lines lw 2 lc rgb colour[i+1] title name[i+1]
unset arrow 1
set ylabel "RMS drift of the u-bar PV / PV anomaly scale"
unset key
plot for [i=0:4] f index i using 1:($3 > 0 ? $3 : 1/0) with lines lw 2 lc rgb colour[i+1] notitle
set ylabel "loop length / initial length"
unset format y
set format y "%g"
plot for [i=0:4] f index i using 1:4 with lines lw 2 lc rgb colour[i+1] notitle
unset multiplot
set print dir."/disorder.txt"
print caption.". Dashed: r = 0.01, the threshold of t_dis (summary.md)."
unset print
