#!/usr/bin/env bash
# Plots the CSV files exo_experiment wrote into DIR as PNG files in DIR (gnuplot):
#   learning_curves.png  cost of the mean policy against update, median and quartiles over the
#                        seeds, one panel per initial exploration magnitude lambda (Fig. 9)
#   exploration.png      exploration magnitude lambda_t against update (Fig. 10)
#   gains.png            initial and final K_P schedule over one gait cycle, first seed (Fig. 11)
# usage: scripts/plot_experiment.sh DIR     (installs gnuplot-nox when it is missing)
set -euo pipefail
dir=${1:?usage: scripts/plot_experiment.sh DIR}
[ -f "$dir/curves_summary.csv" ] || { echo "plot_experiment: no $dir/curves_summary.csv" >&2; exit 2; }
if ! command -v gnuplot >/dev/null; then
  echo "plot_experiment: installing gnuplot-nox" >&2
  if [ "$(id -u)" -eq 0 ]; then SUDO=""; else SUDO="sudo"; fi
  $SUDO apt-get update -qq && $SUDO apt-get install -y -qq gnuplot-nox >/dev/null
fi
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT

# One data file per (algorithm, lambda): update, median, q1, q3, expl median, q1, q3.
awk -F, -v w="$work" 'NR > 1 { f = w "/" $1 "_" $2 ".dat"; print $3, $5, $6, $7, $8, $9, $10 > f }' \
  "$dir/curves_summary.csv"
lambdas=$(awk -F, 'NR > 1 { print $2 }' "$dir/curves_summary.csv" | sort -gu | tr '\n' ' ')
algorithms=$(awk -F, 'NR > 1 && !seen[$1]++ { print $1 }' "$dir/curves_summary.csv" | tr '\n' ' ')
nl=$(echo $lambdas | wc -w)

{
  echo "set terminal png size $((420 * nl)),400 font ',10' noenhanced"
  echo "set output '$dir/learning_curves.png'"
  echo "set multiplot layout 1,$nl title 'Cost of the mean policy (median, quartiles over seeds)'"
  echo "set xlabel 'update'; set ylabel 'cost (Eq. 26-27) [1]'; set grid; set key top right"
  for l in $lambdas; do
    echo "set title 'lambda = $l'"
    plot="plot "
    i=1
    for a in $algorithms; do
      f="$work/${a}_${l}.dat"; [ -f "$f" ] || continue
      plot+="'$f' using 1:3:4 with filledcurves lc $i fs transparent solid 0.2 notitle, "
      plot+="'$f' using 1:2 with lines lw 2 lc $i title '$a', "
      i=$((i + 1))
    done
    echo "${plot%, }"
  done
  echo "unset multiplot"

  echo "set terminal png size $((420 * nl)),400 font ',10' noenhanced"
  echo "set output '$dir/exploration.png'"
  echo "set multiplot layout 1,$nl title 'Exploration magnitude (variance relative to the configured one)'"
  echo "set xlabel 'update'; set ylabel 'lambda_t [1]'; set logscale y; set grid"
  for l in $lambdas; do
    echo "set title 'initial lambda = $l'"
    plot="plot "
    i=1
    for a in $algorithms; do
      f="$work/${a}_${l}.dat"; [ -f "$f" ] || continue
      plot+="'$f' using 1:5 with lines lw 2 lc $i title '$a', "
      i=$((i + 1))
    done
    echo "${plot%, }"
  done
  echo "unset multiplot; unset logscale y"
} > "$work/plot.gp"

if [ -f "$dir/gains.csv" ] && [ "$(wc -l < "$dir/gains.csv")" -gt 1 ]; then
  # Joints with a schedule that changed (the learned ones), for the first algorithm and lambda.
  first=$(awk -F, 'NR == 2 { print $1 "," $2 }' "$dir/gains.csv")
  joints=$(awk -F, -v k="$first" 'NR > 1 && ($1 "," $2) == k && !seen[$5]++ { print $5 }' "$dir/gains.csv")
  plot="plot "
  i=1
  for j in $joints; do
    for which in initial final; do
      awk -F, -v k="$first" -v j="$j" -v w="$which" \
        'NR > 1 && ($1 "," $2) == k && $5 == j && $4 == w { print $6, $7 }' "$dir/gains.csv" \
        > "$work/gain_${j}_${which}.dat"
    done
    # Only the joints that learned (a schedule that changed).
    cmp -s <(cut -d" " -f2 "$work/gain_${j}_initial.dat") <(cut -d" " -f2 "$work/gain_${j}_final.dat") && continue
    [ -s "$work/gain_${j}_final.dat" ] || continue
    plot+="'$work/gain_${j}_initial.dat' using 1:2 with lines lw 2 lc $i dt 2 title '$j initial', "
    plot+="'$work/gain_${j}_final.dat' using 1:2 with lines lw 2 lc $i dt 1 title '$j final', "
    i=$((i + 1))
  done
  {
    echo "set terminal png size 640,400 font ',10' noenhanced"
    echo "set output '$dir/gains.png'"
    echo "set title 'K_P over one gait cycle (${first/,/ lambda=}, first seed)'"
    echo "set xlabel 'phase [rad]'; set ylabel 'K_P [N m/rad]'; set grid; set key outside right"
    echo "${plot%, }"
  } >> "$work/plot.gp"
fi
gnuplot "$work/plot.gp"
ls "$dir"/*.png
