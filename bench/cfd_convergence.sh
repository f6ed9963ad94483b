#!/bin/sh
# Mesh convergence of the OpenFOAM tank for F14 in 2D (docs/cfd.md, "Convergence study"):
# the crest-focused F14 group (wave-only, `duration` s) in the tank at each resolution, against
# the engine's run of the same case; at WG9 the crest and trough [m], their ratios to the
# engine's, and the crest's time offset [s] (> 0: the tank's crest comes later), with the
# cells, the solver's steps and the wall time; then, near the engine's crest (within 1 s), the
# crest and trough ratios and the tank's time lag behind the engine (cross-correlation, 20-40 s).
#
#   bench/cfd_convergence.sh [BUILD_DIR] [DURATION_S] [MESHES] [RANKS] [FLAP]
#   nice -n 10 bench/cfd_convergence.sh build 40 "M37H4 M75H4 M150H4 M300H4" 1 emulated
#   nice -n 10 bench/cfd_convergence.sh build 40 "M150H1 M150H2 M150H4 M150H8" 1 emulated
#
# FLAP is moving (the default) or emulated. With CFD_CONVERGENCE_KEEP=DIR the engine's and
# each mesh's channels stay in DIR as CSV (engine.csv, <mesh>.csv), for the decomposition.
# Long: M150H4 is 22,100 cells (about 10 min of CPU for 40 s with the moving flap, a quarter
# of that emulated); M300H4 about four times that.
set -eu
build="${1:-build}"
duration="${2:-40}"
meshes="${3:-M37H4 M75H4}"
ranks="${4:-1}"
flap="${5:-moving}"
work="$(mktemp -d "${TMPDIR:-/tmp}/cfd-convergence.XXXXXX")"
"$build/bin/basintwin-server" simulate --case F14 --no-floater --duration "$duration" \
  --channels eta.WG9 --out "$work/engine.csv" 2> /dev/null
echo "F14, $duration s, flap $flap, $ranks rank(s), WG9; nproc $(nproc), load $(cut -d' ' -f1-3 /proc/loadavg)"
printf '%-8s %7s %6s %8s %8s %7s %9s %8s %9s %8s\n' mesh cells steps cpu_s wall_s us/c-s crest_m crest/e trough/e dt_s
for mesh in $meshes; do
  out="$work/$mesh"
  "$build/bin/basintwin-server" tank --case F14 --duration "$duration" --mesh "$mesh" \
    --ranks "$ranks" --flap "$flap" --out "$out" --csv "$out.csv" 2> "$out.log" || { echo "$mesh: failed (see $out.log)"; continue; }
  cells=$(sed -n 's/.* \([0-9]*\) cells (.*/\1/p' "$out.log" | head -n 1)
  log="$(ls "$out"/logs/*/log.interIsoFoam)"
  steps=$(grep -c '^Time = ' "$log")
  cpu=$(grep '^ExecutionTime' "$log" | tail -n 1 | awk '{print $3}')
  wall=$(grep '^ExecutionTime' "$log" | tail -n 1 | awk '{print $7}')
  python3 - "$work/engine.csv" "$out.csv" "$mesh" "$cells" "$steps" "$wall" "$cpu" <<'PY'
import csv, sys
def column(path, name):
    rows = list(csv.reader(open(path)))
    i = rows[0].index(name)
    return [float(r[0]) for r in rows[1:]], [float(r[i]) for r in rows[1:]]
t, e = column(sys.argv[1], "eta.WG9")
_, c = column(sys.argv[2], "eta.WG9")
ce, cc = max(e), max(c)
te, tc = t[e.index(ce)], t[c.index(cc)]
cells, steps, cpu = int(sys.argv[4]), int(sys.argv[5]), float(sys.argv[7])
# Within 1 s of the engine's crest, and the tank's lag behind the engine (cross-correlation
# over 20-40 s), printed on a second line.
dt = t[1] - t[0]
k, w = e.index(ce), int(round(1.0 / dt))
i0, i1 = int(round(20 / dt)), min(int(round(40 / dt)), len(e) - w - 1)
lag = max(range(-w, w + 1), key=lambda L: sum(e[i] * c[i + L] for i in range(i0, i1)))
near_c, near_t, near_e = max(c[k - w:k + w]), min(c[k - w:k + w]), min(e[k - w:k + w])
extra = (f"  near the engine's crest: crest {near_c / ce:.3f}, trough {near_t / near_e:.3f} of the "
         f"engine's; lag {lag * dt:+.3f} s")
print(f"{sys.argv[3]:<8} {cells:>7} {steps:>6} {cpu:8.0f} {float(sys.argv[6]):8.0f} "
      f"{1e6 * cpu / (cells * steps):7.2f} {cc:9.4f} {cc / ce:8.3f} {min(c) / min(e):9.3f} "
      f"{tc - te:8.3f}")
print(extra)
PY
done
echo "engine: crest $(python3 -c "
import csv; r=list(csv.reader(open('$work/engine.csv'))); i=r[0].index('eta.WG9'); v=[float(x[i]) for x in r[1:]]; print(round(max(v),4), 'm, trough', round(min(v),4), 'm')")"
if [ -n "${CFD_CONVERGENCE_KEEP:-}" ]; then
  mkdir -p "$CFD_CONVERGENCE_KEEP"
  cp "$work"/*.csv "$CFD_CONVERGENCE_KEEP"/
  for mesh in $meshes; do
    cp "$(ls "$work/$mesh"/logs/*/log.interIsoFoam)" "$CFD_CONVERGENCE_KEEP/$mesh.log.interIsoFoam" 2> /dev/null || true
  done
fi
rm -rf "$work"
