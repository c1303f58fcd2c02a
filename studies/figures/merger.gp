# Figures of the merger study: the quadrature panels (quadrature.gp) and the loop over the PV
# field at each snapshot time, Fig. 5.1 style (the loop figure of circulation.gp, once per time).
#   gnuplot -e "dir='reports/merger'" studies/figures/merger.gp
# Writes dir/quadrature_convergence.png and dir/merger_loop_<T>.png (with their .txt captions)
# for every dir/snapshots/snapshot_<T>_pv.dat.
here = system("dirname '".ARG0."'")
load here."/quadrature.gp"
load here."/merger_adapted.gp"
# The snapshots of the uniform variant (the adapted ones are the same material loop, its tracers
# elsewhere on it): dir/snapshots/uniform with variants, dir/snapshots without.
sdir = system(sprintf("test -d '%s/snapshots/uniform' && echo '%s/snapshots/uniform' || echo '%s/snapshots'", dir, dir, dir))
tags = system(sprintf("ls '%s' 2>/dev/null | sed -n 's/^snapshot_\\([0-9.eE+-]*\\)_pv\\.dat$/\\1/p' | sort -g | tr '\\n' ' '", sdir))
if (words(tags) == 0) { print "merger.gp: no snapshots in ".sdir; exit status 1 }
do for [i = 1:words(tags)] {
  t = word(tags, i)
  r = system(sprintf("gnuplot -e \"dir='%s'\" -e \"snapdir='%s'\" -e \"tag='%s'\" '%s/circulation.gp' >/dev/null 2>&1 && mv '%s/circulation_loop.png' '%s/merger_loop_%s.png' && mv '%s/circulation_loop.txt' '%s/merger_loop_%s.txt' && echo ok", dir, sdir, t, here, dir, dir, t, dir, dir, t))
  if (r ne "ok") { print "merger.gp: the loop figure at T = ".t." failed"; exit status 1 }
}
system(sprintf("rm -f '%s/circulation_convergence.png' '%s/circulation_convergence.txt'", dir, dir))
