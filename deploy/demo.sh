#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine (packages), builds granular and runs the main job through
# the service: a granular-server with its embedded SQLite store on a free loopback port, one
# local worker with a slot per core, two small studies submitted with the `granular` client
# (case A and case B, size spans 0 and 0.5, 150 grains, 30 % strain), watched to the end, and
# their steady-state tables printed, and granular-dashboard serving web pages over them (its
# address is printed; run from a terminal, the demo keeps it up until Ctrl-C). Progress and
# logs on stderr; the tables on stdout.
# The server's data (SQLite file, HDF5 archives) stays in ${GRANULAR_DEMO_DATA:-demo-data}/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/install-deps.sh >&2
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >&2
cmake --build build -j "$(nproc)" --target granular-server granular-worker granular granular-dashboard >&2

data="${GRANULAR_DEMO_DATA:-demo-data}"
mkdir -p "$data"
rm -f "$data/port" "$data/metrics-port" "$data/dashboard-port"
pids=()
cleanup() {
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap cleanup EXIT

./build/server/granular-server --listen 127.0.0.1:0 --port-file "$data/port" --data "$data" \
  --metrics-listen 127.0.0.1:0 --metrics-port-file "$data/metrics-port" 2>"$data/server.log" &
pids+=($!)
for _ in $(seq 100); do [ -s "$data/port" ] && break; sleep 0.1; done
[ -s "$data/port" ] || { cat "$data/server.log" >&2; echo "demo: the server did not start" >&2; exit 1; }
export GRANULAR_SERVER="127.0.0.1:$(cat "$data/port")"
echo "demo: server on $GRANULAR_SERVER (log: $data/server.log)" >&2
for _ in $(seq 50); do [ -s "$data/metrics-port" ] && break; sleep 0.1; done
[ -s "$data/metrics-port" ] || { cat "$data/server.log" >&2; echo "demo: no metrics port" >&2; exit 1; }
metrics="http://127.0.0.1:$(cat "$data/metrics-port")/metrics"
echo "demo: metrics (Prometheus text) at $metrics" >&2

./build/dashboard/granular-dashboard --listen 127.0.0.1:0 --port-file "$data/dashboard-port" \
  --metrics "127.0.0.1:$(cat "$data/metrics-port")" 2>"$data/dashboard.log" &
pids+=($!)
for _ in $(seq 50); do [ -s "$data/dashboard-port" ] && break; sleep 0.1; done
[ -s "$data/dashboard-port" ] || { cat "$data/dashboard.log" >&2; echo "demo: the dashboard did not start" >&2; exit 1; }
dashboard_port=$(cat "$data/dashboard-port")
echo "demo: dashboard at http://127.0.0.1:$dashboard_port/ (log: $data/dashboard.log)" >&2

./build/worker/granular-worker serve --slots "$(nproc)" --work "$data/worker" \
  2>"$data/worker.log" &
pids+=($!)

studies=()
for file in docs/examples/small-study-A.json docs/examples/small-study-B.json; do
  id=$(./build/client/granular submit "$file" --json | sed -n 's/.*"id": *"\(st-[0-9a-f]*\)".*/\1/p' | head -1)
  [ -n "$id" ] || { echo "demo: submitting $file failed" >&2; exit 1; }
  echo "demo: submitted $file as $id" >&2
  studies+=("$id")
done
for id in "${studies[@]}"; do
  ./build/client/granular watch "$id" >&2
done
for id in "${studies[@]}"; do
  echo "== study $id"
  ./build/client/granular results "$id"
done
# What an operator's scraper sees once both studies are done: the runs by state (bash's own
# /dev/tcp: a fresh machine may have neither curl nor python).
echo "== metrics ($metrics)"
exec 3<>"/dev/tcp/127.0.0.1/$(cat "$data/metrics-port")"
printf 'GET /metrics HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n' >&3
grep -E '^granular_(runs|studies)\{|^granular_artifact_bytes ' <&3 || true
exec 3<&-

# The dashboard's JSON API lists both studies (the pages read the same API).
echo "== dashboard (http://127.0.0.1:$dashboard_port/)"
exec 3<>"/dev/tcp/127.0.0.1/$dashboard_port"
printf 'GET /api/studies HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n' >&3
listed=$(cat <&3)
exec 3<&-
for id in "${studies[@]}"; do
  case "$listed" in
    *"\"$id\""*) echo "dashboard lists $id: http://127.0.0.1:$dashboard_port/studies/$id" ;;
    *) echo "demo: the dashboard does not list $id" >&2; exit 1 ;;
  esac
done
echo "compare both: http://127.0.0.1:$dashboard_port/compare?studies=$(IFS=,; echo "${studies[*]}")"
if [ -t 0 ] && [ -t 1 ]; then
  echo "demo: the server, worker and dashboard stay up; Ctrl-C to stop" >&2
  wait
fi
