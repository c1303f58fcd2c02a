# Shared settings and helpers of the study figures (loaded by circulation.gp, energy.gp, ...).
# Each figure script is called as
#   gnuplot -e "dir='reports/circulation'" studies/figures/circulation.gp
# and reads the study's plot_index.dat, plot_data.dat and energy_series.dat in `dir` (formats
# in docs/studies.md, "Figures and the report"), writing <name>.png and its one-line caption
# <name>.txt into `dir`.
if (!exists("dir")) dir = "."

# One look for every figure: PNG by cairo, 900 x 640 unless a script says otherwise.
font_name = "DejaVu Sans"
set terminal pngcairo enhanced color size 900,640 font font_name.",11" linewidth 1.3
set encoding utf8
set tics nomirror out
set border 3 linewidth 1.0
set grid xtics ytics mxtics mytics lt 1 lc rgb "#e4e4e4" lw 0.6, lt 1 lc rgb "#f2f2f2" lw 0.4
set key box opaque samplen 2.5 spacing 1.1 font ",10"

# Line colours (colour-blind safe: Okabe-Ito).
array colour[8] = ["#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#F0E442"]

# Shell helpers (awk, sed and sort only). To stop when an input is missing:
#   f = "..."; @NEED
NEED = 'if (!file_exists(f)) { print sprintf("%s: missing %s", ARG0, f); exit status 1 }'

file_exists(f) = int(system(sprintf("test -f '%s' && echo 1 || echo 0", f)))
# Field `col` (1-based) of the rows of plot_index.dat selected by an awk condition, space separated.
index_field(file, cond, col) = system(sprintf("awk '!/^#/ && NF >= 8 && (%s) {print $%d}' '%s' | tr '\\n' ' '", cond, col, file))
# The series variant name (the quoted fifth field, quotes removed) of index i.
variant_of(file, i) = system(sprintf("awk '!/^#/ && $1 == %d {s = $0; sub(/^[^\"]*\"/, \"\", s); sub(/\".*$/, \"\", s); print s}' '%s'", i, file))
# Order and log-constant of index i (fields counted from the end: the variant may hold spaces).
order_of(file, i) = real(system(sprintf("awk '!/^#/ && $1 == %d {print ($(NF-2) == \"nan\" ? \"NaN\" : $(NF-2))}' '%s'", i, file)))
logc_of(file, i)  = real(system(sprintf("awk '!/^#/ && $1 == %d {print ($(NF-1) == \"nan\" ? \"NaN\" : $(NF-1))}' '%s'", i, file)))
status_of(file, i) = system(sprintf("awk '!/^#/ && $1 == %d {print $NF}' '%s'", i, file))
trev_of(file, i) = real(system(sprintf("awk '!/^#/ && $1 == %d {print $4}' '%s'", i, file)))
# Points used / dropped in block i of plot_data.dat.
n_used(file, i)    = int(system(sprintf("awk '/^# index/ {b = $3 + 0} !/^#/ && NF >= 6 && b == %d && $5 == 1 {n++} END {print n + 0}' '%s'", i, file)))
n_dropped(file, i) = int(system(sprintf("awk '/^# index/ {b = $3 + 0} !/^#/ && NF >= 6 && b == %d && $5 == 0 {n++} END {print n + 0}' '%s'", i, file)))
# Points of block i excluded before the analysis (column 7 = 1: a disordered run), and the reason
# of its first excluded point ("disordered at t = 2.5 revolutions (...)", from the block's
# "# excluded VALUE: REASON" lines), "" when none. Excluded points also have used = 0.
n_excluded(file, i) = int(system(sprintf("awk '/^# index/ {b = $3 + 0} !/^#/ && NF >= 7 && b == %d && $7 == 1 {n++} END {print n + 0}' '%s'", i, file)))
excluded_reason(file, i) = system(sprintf("awk '/^# index/ {b = $3 + 0} /^# excluded / && b == %d {sub(/^# excluded [^:]*: /, \"\"); print; exit}' '%s'", i, file))
# The excluded values of block i, comma separated ("512" or "256, 512").
excluded_values(file, i) = system(sprintf("awk '/^# index/ {b = $3 + 0} !/^#/ && NF >= 7 && b == %d && $7 == 1 {s = s (s == \"\" ? \"\" : \", \") $1} END {print s}' '%s'", i, file))
# Extremes of column c over the used points of block i (where fit lines are drawn); over all
# its points when the fit used none (no line is drawn then, but the range stays valid).
col_min(file, i, c) = real(system(sprintf("awk '/^# index/ {b = $3 + 0} !/^#/ && NF >= 6 && b == %d {if (a == \"\" || $%d < a) a = $%d; if ($5 == 1 && (m == \"\" || $%d < m)) m = $%d} END {print (m != \"\" ? m : (a != \"\" ? a : 1))}' '%s'", i, c, c, c, c, file)))
col_max(file, i, c) = real(system(sprintf("awk '/^# index/ {b = $3 + 0} !/^#/ && NF >= 6 && b == %d {if (a == \"\" || $%d > a) a = $%d; if ($5 == 1 && (m == \"\" || $%d > m)) m = $%d} END {print (m != \"\" ? m : (a != \"\" ? a : 2))}' '%s'", i, c, c, c, c, file)))
isnan(x) = (x != x)
fmt_order(x) = isnan(x) ? "not asymptotic" : sprintf("order %.2f", x)
fmt_rev(T) = sprintf("%g revolution%s", T, T == 1 ? "" : "s")
# A legend entry for a fitted series: "name: fitted order 2.00, 5 of 6 points used".
fit_title(name, p, used, total) = isnan(p) ? sprintf("%s: not asymptotic (no order fitted)", name) : \
    sprintf("%s: fitted order %.2f, %d of %d points used", name, p, used, total)
# Tics at the distinct values of column 1 of a data file (the refinement levels), as a
# gnuplot tic list "(a, b, ...)".
level_tics(file) = system(sprintf("awk '!/^#/ && NF >= 6 {print $1}' '%s' | sort -g -u | awk 'BEGIN {printf \"(\"} {printf \"%%s%%g\", (NR > 1 ? \", \" : \"\"), $1} END {printf \")\"}'", file))

# Canvas: scripts set canvas_w, canvas_h and then @SIZE.
canvas_w = 900
canvas_h = 640
SIZE = 'set terminal pngcairo size canvas_w, canvas_h'

# Caption: with `fig` (file stem) and `caption` (one line, no double quotes) set,
#   @CAPTION
# writes dir/fig.txt (the one-line caption the report quotes) and puts the caption, wrapped at
# `caption_width` characters, as label 99 at the bottom of the PNG; @CAPTION_MARGIN then sets
# a bottom margin that holds the x label and the caption's n_lines lines (set by @WRAP).
caption_width = 130
caption_px = 15.0        # height of one caption line in pixels (9.5 pt)
caption_bottom_px = 8.0  # pixels below the last line
WRAP = 'wrapped = ""; line = ""; n_lines = 1; do for [w in caption] { if (strlen(line) + strlen(w) + 1 > caption_width) { wrapped = wrapped . line . "\n"; line = w; n_lines = n_lines + 1 } else { line = (line eq "") ? w : line . " " . w } }; wrapped = wrapped . line'
CAPTION = 'set print dir."/".fig.".txt"; print caption; set print; @WRAP; set label 99 wrapped at screen 0.012, screen (caption_bottom_px + (n_lines - 1) * caption_px) / canvas_h left front font ",9.5" noenhanced'
CAPTION_MARGIN = 'set bmargin at screen (caption_bottom_px + n_lines * caption_px + 62.0) / canvas_h'
