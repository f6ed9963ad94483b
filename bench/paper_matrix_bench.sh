#!/usr/bin/env bash
# Issue 20's matrix target: the paper's matrix (8 pairs, 16 coupled runs of 60 s at 200 Hz, 8
# decompositions) through the server, submission to the last decomposition, as a new user
# would run it: `basintwin batch --matrix paper --wait` against a fresh
# `basintwin-server serve --workers 2` (bench/RESULTS.md).
#   bench/paper_matrix_bench.sh [BUILD_DIR] [REPEATS]
# Prints the machine's load before and after each repeat, the wall time of the batch command
# and each run's wall time as the server logged it (a run's wall time against its CPU time
# shows what share of a core the workers had).
set -euo pipefail
build=${1:-build}
repeats=${2:-1}
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=bench/server_bench_lib.sh
. "$here/server_bench_lib.sh"
echo "nproc $(nproc), commit $(git -C "$here" rev-parse --short HEAD)"

for i in $(seq "$repeats"); do
  port=$((50900 + i))
  start_server "$work/serve-$i.log" --data-dir "$work/data-$i" --grpc-listen "127.0.0.1:$port" \
    --workers 2
  echo "repeat $i: load before $(cut -d' ' -f1-3 /proc/loadavg)"
  t0=$(now)
  "$cli" --server "127.0.0.1:$port" batch --matrix paper --wait > "$work/batch-$i.log"
  t1=$(now)
  echo "repeat $i: $(awk "BEGIN { printf \"%.1f\", $t1 - $t0 }") s from submission to the last decomposition," \
    "load after $(cut -d' ' -f1-3 /proc/loadavg)"
  grep -E "SUCCEEDED in" "$work/serve-$i.log" | sed 's/^[^ ]* core: /  /'
  stop_server
done
