#!/usr/bin/env bash
# Mixed load on one utcell-server: 64 keep-alive clients (wrk) for a while, split over
# job status polls, A-scan reads of a completed scan, the cached C-scan PNG and small plan
# job submissions. Prints requests/s, p50/p99 latency and status counts per kind, errors,
# and the server's peak RSS (VmHWM); then checks that a full queue answers 503 with
# Retry-After. Only 127.0.0.1; the server is stopped and the temp dir removed on exit.
#   tests/bench/load_test.sh [-d SECONDS] [-c CLIENTS] [UTCELL_BINARY]
#     -d  measured duration (default 60; -d 5 for a quick run)
#     -c  concurrent clients in total (default 64, at least 8)
#     UTCELL_BINARY  default build/release/server/utcell-server
# Needs wrk, curl and jq (scripts/install-deps.sh --bench). Exits 3 on errors.
set -euo pipefail

duration=60
clients=64
usage() { sed -n '2,11p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
while getopts "d:c:h" opt; do
  case "$opt" in
    d) duration=$OPTARG ;;
    c) clients=$OPTARG ;;
    *) usage ;;
  esac
done
shift $((OPTIND - 1))
[ $# -le 1 ] || usage
[[ "$duration" =~ ^[1-9][0-9]*$ && "$duration" -le 3600 ]] ||
  { echo "load_test: -d wants 1..3600 seconds, got '$duration'" >&2; exit 2; }
[[ "$clients" =~ ^[0-9]+$ && "$clients" -ge 8 && "$clients" -le 1024 ]] ||
  { echo "load_test: -c wants 8..1024 clients, got '$clients'" >&2; exit 2; }

repo=$(cd "$(dirname "$0")/../.." && pwd)
binary=${1:-$repo/build/release/server/utcell-server}
[ -x "$binary" ] || { echo "load_test: no executable at $binary (build it first)" >&2; exit 1; }
for tool in wrk curl jq; do
  command -v "$tool" >/dev/null || { echo "load_test: $tool not found" >&2; exit 1; }
done

tmp=$(mktemp -d /tmp/utcell_load.XXXXXX)
server_pid=""
stop_server() {  # SIGTERM, then SIGKILL after 10 s
  local pid=$server_pid
  server_pid=""
  [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null || return 0
  kill -TERM "$pid" 2>/dev/null || true
  for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
  kill -KILL "$pid" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
}
cleanup() {
  stop_server
  rm -rf "$tmp"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# start_server NAME ARGS...: sets server_pid and base.
start_server() {
  local name=$1
  shift
  "$binary" --bind 127.0.0.1 --port 0 --db "$tmp/$name.db" "$@" \
    >"$tmp/$name.out" 2>"$tmp/$name.err" &
  server_pid=$!
  for _ in $(seq 300); do
    if grep -q '^listening on ' "$tmp/$name.out" 2>/dev/null; then
      base=$(sed -n 's/^listening on \(http:[^ ]*\).*/\1/p' "$tmp/$name.out" | head -1)
      return 0
    fi
    kill -0 "$server_pid" 2>/dev/null || break
    sleep 0.1
  done
  echo "load_test: the server did not start:" >&2
  cat "$tmp/$name.err" >&2
  exit 1
}

box='{"name": "PMMA box (load)", "material": "pmma",
  "shape": {"type": "semi_enclosed_box", "length_mm": 520, "width_mm": 500,
            "height_mm": 400, "thickness_mm": 12},
  "defects": [{"type": "disc", "surface": "x+", "center_mm": [230, 200],
               "diameter_mm": 5, "depth_mm": 0, "transmission": 0}]}'
# scan_job PART V_EXTENT CLOCK SPEED
scan_job() {
  cat <<EOF
{"mode": "through_transmission", "part_id": "$1",
 "scan": {"surface": "x+", "region_mm": {"u": [200, 300], "v": [190, $((190 + $2))]},
          "pattern": "zigzag", "scan_axis": "u", "step_pitch_mm": 0.5,
          "sampling_pitch_mm": 0.5, "speed_mm_per_s": $4},
 "cell": {"preset": "dual_staubli", "master_tool": "extension_arm"},
 "ultrasound": {"probe": {"frequency_mhz": 2.25, "element_diameter_mm": 12.7,
                          "bandwidth": 0.6},
                "water_path_mm": "optimal", "gain_db": 20, "sample_rate_mhz": 50,
                "record_length_us": 20},
 "emulation": {"clock": "$3", "seed": 1}}
EOF
}
# A plan job at coarse pitch (11 lines of 21 points).
plan_job() {
  cat <<EOF
{"mode": "plan", "part_id": "$1",
 "scan": {"surface": "x+", "region_mm": {"u": [200, 300], "v": [150, 250]},
          "pattern": "zigzag", "scan_axis": "u", "step_pitch_mm": 10,
          "sampling_pitch_mm": 5, "speed_mm_per_s": 50},
 "cell": {"preset": "dual_staubli", "master_tool": "extension_arm"}}
EOF
}
post() { curl -sS -m 30 -H 'Content-Type: application/json' --data-binary "$2" "$base$1"; }
wait_job() {  # wait_job ID [SECONDS]: prints the final state
  local state=""
  for _ in $(seq $((${2:-120} * 10))); do
    state=$(curl -sS -m 10 "$base/api/v1/jobs/$1" | jq -r .state)
    case "$state" in completed|failed|cancelled) break ;; esac
    sleep 0.1
  done
  echo "$state"
}

# ---------------------------------------------------------------- set-up
start_server load
part=$(post /api/v1/parts "$box" | jq -r .id)
# A completed scan to read A-scans (and the C-scan) from: 21 lines of 201 records.
scan=$(post /api/v1/jobs "$(scan_job "$part" 10 fast 50)" | jq -r .id)
[ "$(wait_job "$scan" 300)" = completed ] ||
  { echo "load_test: the set-up scan did not complete" >&2; exit 1; }
records=$(curl -sS "$base/api/v1/jobs/$scan" | jq -r .progress.points_done)
# Jobs to poll: the scan and 15 plan jobs.
ids=("$scan")
for _ in $(seq 15); do ids+=("$(post /api/v1/jobs "$(plan_job "$part")" | jq -r .id)"); done
for id in "${ids[@]}"; do
  [ "$(wait_job "$id")" = completed ] || { echo "load_test: job $id failed" >&2; exit 1; }
done
cscan_status=$(curl -s -o /dev/null -w '%{http_code}' "$base/api/v1/jobs/$scan/cscan.png")

# ---------------------------------------------------------------- wrk scripts
# Every script counts statuses per thread and prints them at the end.
common='
local threads = {}
function setup(thread) table.insert(threads, thread) end
function init(args) statuses = {} end
function response(status, headers, body)
  statuses[status] = (statuses[status] or 0) + 1
end
function done(summary, latency, requests)
  local total = {}
  for _, t in ipairs(threads) do
    for status, n in pairs(t:get("statuses")) do total[status] = (total[status] or 0) + n end
  end
  for status, n in pairs(total) do io.write(string.format("status %d %d\n", status, n)) end
  io.write(string.format("p50_us %d\np99_us %d\nrps %.1f\nerrors %d\n",
    latency:percentile(50), latency:percentile(99), summary.requests / (summary.duration / 1e6),
    summary.errors.connect + summary.errors.read + summary.errors.write + summary.errors.timeout))
end
'
ids_lua=$(printf '"%s",' "${ids[@]}")
cat >"$tmp/poll.lua" <<EOF
$common
local ids = {${ids_lua%,}}
math.randomseed(1)
function request() return wrk.format("GET", "/api/v1/jobs/" .. ids[math.random(#ids)]) end
EOF
cat >"$tmp/ascan.lua" <<EOF
$common
math.randomseed(2)
function request()
  return wrk.format("GET", "/api/v1/jobs/$scan/ascans/" .. math.random(0, $records - 1))
end
EOF
cat >"$tmp/cscan.lua" <<EOF
$common
function request() return wrk.format("GET", "/api/v1/jobs/$scan/cscan.png") end
EOF
# Submissions are paced (wrk's delay()): each client posts a plan job every 250 ms,
# so the single worker keeps up and the queue stays short.
plan_body=$(plan_job "$part" | tr -d '\n' | sed 's/"/\\"/g')
cat >"$tmp/submit.lua" <<EOF
$common
function delay() return 250 end
function request()
  return wrk.format("POST", "/api/v1/jobs", {["Content-Type"] = "application/json"},
                    "$plan_body")
end
EOF

# ---------------------------------------------------------------- the load
# Clients per kind: 2 submitters, the C-scan a quarter (if served), A-scans a third,
# polls the rest.
submitters=2
if [ "$cscan_status" = 200 ]; then cscan_clients=$((clients / 4)); else cscan_clients=0; fi
ascan_clients=$((clients / 3))
poll_clients=$((clients - submitters - cscan_clients - ascan_clients))
declare -A kind_clients=([poll]=$poll_clients [ascan]=$ascan_clients
                         [cscan]=$cscan_clients [submit]=$submitters)
wrk_pids=()
run() {  # run KIND: wrk in the background, output in $tmp/KIND.wrk
  wrk -t1 -c"${kind_clients[$1]}" -d"${duration}s" --timeout 10s -s "$tmp/$1.lua" \
    "$base" >"$tmp/$1.wrk" 2>&1 &
  wrk_pids+=($!)
}
echo "load: $clients clients for ${duration}s on $base (server pid $server_pid)"
run poll
run ascan
[ "$cscan_clients" -eq 0 ] || run cscan
run submit
wait "${wrk_pids[@]}"
peak_rss_kb=$(awk '/^VmHWM/ {print $2}' "/proc/$server_pid/status")
rss_kb=$(awk '/^VmRSS/ {print $2}' "/proc/$server_pid/status")
queued_after=$(curl -sS "$base/api/v1/jobs?limit=1000" | jq '[.items[] | select(.state != "completed")] | length')

failed=0
printf '\n%-8s %8s %10s %10s %10s  %s\n' kind clients req/s p50_ms p99_ms statuses
for kind in poll ascan cscan submit; do
  f="$tmp/$kind.wrk"
  if [ ! -f "$f" ]; then
    printf '%-8s %8s  skipped: GET cscan.png answered %s\n' "$kind" 0 "$cscan_status"
    continue
  fi
  if ! grep -q '^rps ' "$f"; then cat "$f" >&2; failed=1; continue; fi
  n=${kind_clients[$kind]}
  statuses=$(awk '/^status/ {printf "%s:%s ", $2, $3}' "$f")
  printf '%-8s %8s %10s %10.2f %10.2f  %s errors:%s\n' "$kind" "$n" \
    "$(awk '/^rps/ {print $2}' "$f")" \
    "$(awk '/^p50_us/ {print $2 / 1000}' "$f")" \
    "$(awk '/^p99_us/ {print $2 / 1000}' "$f")" \
    "$statuses" "$(awk '/^errors/ {print $2}' "$f")"
  # Errors: socket errors, or any status but the expected success (503 only for
  # submissions, where a full queue is the contract).
  want=200
  [ "$kind" = submit ] && want=202
  bad=$(awk -v want="$want" -v kind="$kind" \
    '/^status/ && $2 != want && !(kind == "submit" && $2 == 503) {s += $3} END {print s + 0}' "$f")
  socket=$(awk '/^errors/ {print $2}' "$f")
  [ "$bad" -eq 0 ] && [ "$socket" -eq 0 ] || failed=1
done
echo "server peak RSS (VmHWM): $((peak_rss_kb / 1024)) MiB; RSS after the load: $((rss_kb / 1024)) MiB"
echo "jobs not completed right after the load (queued or running): $queued_after"
[ "$cscan_status" = 200 ] || echo "note: cscan.png answered $cscan_status; C-scan fetches were skipped"
stop_server

# ---------------------------------------------------------------- a full queue
# One worker busy with a realtime scan, at most 2 queued: the third queued job is refused.
start_server queue --max-queued-jobs 2 --workers 1
part=$(post /api/v1/parts "$box" | jq -r .id)
busy=$(post /api/v1/jobs "$(scan_job "$part" 20 realtime 500)" | jq -r .id)
for _ in $(seq 100); do
  [ "$(curl -sS "$base/api/v1/jobs/$busy" | jq -r .state)" = queued ] || break
  sleep 0.05
done
codes=()
for _ in 1 2 3 4; do
  codes+=("$(curl -sS -o "$tmp/queue.body" -D "$tmp/queue.headers" -w '%{http_code}' \
    -H 'Content-Type: application/json' --data-binary "$(plan_job "$part")" "$base/api/v1/jobs")")
done
retry_after=$(tr -d '\r' <"$tmp/queue.headers" | awk -F': ' 'tolower($1) == "retry-after" {print $2}')
echo "full queue (--max-queued-jobs 2, worker busy): POST /api/v1/jobs answered ${codes[*]};" \
  "Retry-After: ${retry_after:-none}; $(jq -r .detail "$tmp/queue.body")"
curl -sS -o /dev/null -X POST "$base/api/v1/jobs/$busy/cancel" || true
if [ "${codes[2]}" != 503 ] || [ "${codes[3]}" != 503 ] || [ -z "$retry_after" ] ||
  [ "${codes[0]}" != 202 ] || [ "${codes[1]}" != 202 ]; then
  echo "load_test: the full queue did not answer 202 202 503 503 with Retry-After" >&2
  failed=1
fi
[ "$failed" -eq 0 ] || { echo "load_test: errors (see above)" >&2; exit 3; }
echo "load_test: 0 errors"
