#!/bin/sh
# The OpenFOAM tank's cost (docs/cfd.md): runs a catalogue case (F14 by default) as a wave-only
# tank case at the given resolutions and rank counts through `basintwin-server tank --csv` and
# prints, per run, the cells, the solver's time steps, its CPU time (ExecutionTime, the master
# rank's) and wall time (ClockTime), and the CPU time per cell-step (ExecutionTime / (cells x
# steps)). EXTRA is passed on to `basintwin-server tank` (the 3D tank, a short window).
#
#   bench/cfd_tank_bench.sh [BUILD_DIR] [DURATION_S] [MESHES] [RANKS] [CASE] [EXTRA]
#   bench/cfd_tank_bench.sh build 40 "M40H4 M75H4" "1 2"
#   bench/cfd_tank_bench.sh build 10 "M10H2 M20H2" "1 2" F14s \
#       "--dimensions 3 --aspect 2 --focus-time 10 --gauges WG9,WG4"
#
# Run it at nice 10 on a shared machine; it needs OpenFOAM v1912 (Debian package openfoam).
set -eu
build="${1:-build}"
duration="${2:-40}"
meshes="${3:-M40H4}"
ranks_list="${4:-1 2}"
case_name="${5:-F14}"
extra="${6:-}"
work="$(mktemp -d "${TMPDIR:-/tmp}/cfd-bench.XXXXXX")"
printf '%-8s %5s %7s %7s %9s %9s %12s\n' mesh ranks cells steps cpu_s wall_s us/cell-step
for mesh in $meshes; do
  for ranks in $ranks_list; do
    out="$work/$mesh-$ranks"
    # shellcheck disable=SC2086 # EXTRA is a list of options
    "$build/bin/basintwin-server" tank --case "$case_name" --duration "$duration" --mesh "$mesh" \
      --ranks "$ranks" --out "$out" --csv "$out.csv" $extra 2> "$out.log"
    cells=$(sed -n 's/.* \([0-9]*\) cells (.*/\1/p' "$out.log" | head -n 1)
    log="$(ls -d "$out"/run-*/log.interIsoFoam 2>/dev/null || ls -d "$out"/logs/*/log.interIsoFoam)"
    steps=$(grep -c '^Time = ' "$log")
    last=$(grep '^ExecutionTime' "$log" | tail -n 1)
    cpu=$(echo "$last" | awk '{print $3}')
    wall=$(echo "$last" | awk '{print $7}')
    per=$(awk -v c="$cpu" -v n="$cells" -v s="$steps" 'BEGIN {printf "%.2f", 1e6 * c / (n * s)}')
    printf '%-8s %5s %7s %7s %9s %9s %12s\n' "$mesh" "$ranks" "$cells" "$steps" "$cpu" "$wall" "$per"
  done
done
rm -rf "$work"
