# Shared by the bench scripts that start a server (source it after setting `build`): the
# binaries, a scratch folder removed at exit with the server stopped, `now`, and
#   start_server LOG ARGS...   basintwin-server serve ARGS in the background, its output in
#                              LOG; waits up to 10 s for its "listening on" line; $pid is its PID
#   stop_server                stops it (SIGTERM) and waits for it.
server=$build/bin/basintwin-server
cli=$build/bin/basintwin
work=$(mktemp -d)
pid=
stop_server() {
  if [ -n "$pid" ]; then kill "$pid" 2>/dev/null || true; wait "$pid" 2>/dev/null || true; fi
  pid=
}
cleanup() {
  stop_server
  rm -rf "$work"
}
trap cleanup EXIT
now() { date +%s.%N; }
start_server() {
  local log=$1
  shift
  "$server" serve "$@" > "$log" 2>&1 &
  pid=$!
  for _ in $(seq 100); do
    grep -q "listening on" "$log" 2>/dev/null && return 0
    sleep 0.1
  done
  echo "the server did not start within 10 s; its log ($log):" >&2
  cat "$log" >&2
  return 1
}
