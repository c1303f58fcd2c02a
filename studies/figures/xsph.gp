# Figures of the xsph study: |e_M| against M per eps and loop (eq. 4.1 tracers "interpolated", the
# particles' loop with its momentum "momentum" and its drift velocity "drift"), at T = 0.01 and 0.04
# revolutions (t = 0.02 and 0.08), drawn by schemes.gp.
#   gnuplot -e "dir='reports/xsph'" studies/figures/xsph.gp
# Writes xsph_circulation_T0.01.png/.txt and xsph_circulation_T0.04.png/.txt into dir.
here = system("dirname '".ARG0."'")
what = "per XSPH eps and loop"
where = "for SPH Wendland C2 (hs = 2.0 dp) with XSPH eps = 0 ... 1: tracers following eq. 4.1 (interpolated) and the particles' loop with the circulation of its momentum and of its drift velocity"
T = 0.01
fig = "xsph_circulation_T0.01"
call here."/schemes.gp"
reset
T = 0.04
fig = "xsph_circulation_T0.04"
call here."/schemes.gp"
