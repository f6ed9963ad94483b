#!/usr/bin/env bash
# The calibration server job's cost against the offline command, and what a running fit does
# to a run beside it (docs/calibration.md, "The server job"; bench/RESULTS.md).
#   bench/calibration_server_bench.sh [BUILD_DIR] [REPEATS]
# (a) `basintwin-server calibrate` on bench/data/spar-recovery.json (the four-parameter spar
#     recovery of calibration_fit_test, written out from server/calibration/test_floaters.hpp:
#     recovery_spec(20, 10, 1e-4, 0.02)), 2 engine threads;
# (b) the same spec as a server job: `basintwin calibrate --wait` against a fresh
#     `basintwin-server serve --calibration-threads 2`, submission to SUCCEEDED;
# (c) one catalogue F11 run (60 s, coupled) on that server alone, then while the long variant
#     (spar-recovery-long.json: 300 s decays) is being fitted.
set -euo pipefail
build=${1:-build}
repeats=${2:-3}
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=bench/server_bench_lib.sh
. "$here/server_bench_lib.sh"
echo "nproc $(nproc), load $(cut -d' ' -f1-3 /proc/loadavg), commit $(git -C "$here" rev-parse --short HEAD)"

for i in $(seq "$repeats"); do
  t0=$(now)
  "$server" calibrate --spec "$here/data/spar-recovery.json" --out "$work/offline-$i" --threads 2 --quiet
  t1=$(now)
  printf 'offline calibrate: %.2f s wall (fit %.2f s)\n' "$(echo "$t1 - $t0" | bc)" \
    "$(python3 -c "import json; print(json.load(open('$work/offline-$i/result.json'))['wall_seconds'])")"
done

port=$((20000 + RANDOM % 20000))
start_server "$work/server.log" --data-dir "$work/data" --grpc-listen 127.0.0.1:$port \
  --workers 2 --calibration-threads 2
for i in $(seq "$repeats"); do
  spec="$work/spec-$i.json"
  python3 -c "import json; d=json.load(open('$here/data/spar-recovery.json')); d['calibrated_id']='bench-$i'; json.dump(d, open('$spec', 'w'))"
  t0=$(now)
  "$cli" --server 127.0.0.1:$port calibrate "$spec" --wait > /dev/null 2>&1
  t1=$(now)
  printf 'server job (submit to SUCCEEDED): %.2f s\n' "$(echo "$t1 - $t0" | bc)"
done

f11() {
  local t0 t1
  t0=$(now)
  "$cli" --server 127.0.0.1:$port submit F11 --fresh --wait > /dev/null 2>&1
  t1=$(now)
  echo "$t1 - $t0" | bc
}
printf 'F11 run alone: %.2f s\n' "$(f11)"
"$cli" --server 127.0.0.1:$port calibrate "$here/data/spar-recovery-long.json" > /dev/null 2>&1
sleep 3
printf 'F11 run beside a running calibration: %.2f s\n' "$(f11)"
"$cli" --server 127.0.0.1:$port calibrations | tail -n +2
