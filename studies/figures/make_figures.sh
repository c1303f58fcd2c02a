#!/usr/bin/env bash
# Make the figures of one study from the files it wrote:
#   studies/figures/make_figures.sh DIR STUDY      e.g.  reports/circulation circulation
# runs studies/figures/STUDY.gp on DIR: the PNGs and their one-line .txt captions are written
# into DIR, and DIR/figures.txt says which were drawn, in how many seconds, by which gnuplot. Exit status: 0 done; 1 the script failed (a missing input is named); 2 bad arguments,
# no script for STUDY, or gnuplot not installed (Debian: apt-get install gnuplot-nox, which
# `make deps` installs).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
if [ $# -ne 2 ]; then
  echo "usage: $0 DIR STUDY   (STUDY one of: $(cd "$here" && ls *.gp | grep -v '^common\.gp$' | sed 's/\.gp$//' | tr '\n' ' '))" >&2
  exit 2
fi
dir=$1
study=$2
script="$here/$study.gp"
if [ ! -f "$script" ]; then
  echo "make_figures: no figure script for study '$study' ($script)" >&2
  exit 2
fi
if [ ! -d "$dir" ]; then
  echo "make_figures: $dir is not a directory (run the study first)" >&2
  exit 2
fi
if ! command -v gnuplot >/dev/null 2>&1; then
  echo "make_figures: gnuplot is not installed, so the figures of $study were not made." >&2
  echo "make_figures: install it with 'apt-get install gnuplot-nox' (or 'make deps')." >&2
  exit 2
fi
if ! gnuplot -e "set terminal pngcairo" -e "exit" >/dev/null 2>&1; then
  echo "make_figures: this gnuplot has no pngcairo terminal (install gnuplot-nox)." >&2
  exit 2
fi
# gnuplot's own messages go to stderr; a figure script that finds no data exits 1.
start=$(date +%s%N)
# dir is passed as a gnuplot string: refuse quotes that would break it.
case "$dir" in *\'*|*\"*) echo "make_figures: quotes in the directory name are not supported: $dir" >&2; exit 2 ;; esac
if ! gnuplot -e "dir='$dir'" "$script"; then
  echo "make_figures: $script failed on $dir" >&2
  exit 1
fi
end=$(date +%s%N)
made=$(cd "$dir" && ls -1 -- *.png 2>/dev/null | paste -s -d ' ' -)
secs=$(awk -v a="$start" -v b="$end" 'BEGIN {printf "%.1f", (b - a) / 1e9}')
# One line for the report (kelvin report quotes it): what was drawn, how long it took, by what.
printf '%s in %s s (%s)\n' "$(echo "$made" | sed 's/ /, /g')" "$secs" "$(gnuplot --version)" > "$dir/figures.txt"
echo "make_figures: $study: $made in $secs s"
