#!/usr/bin/env bash
# GET /healthz (or a job's cached C-scan PNG) on utcell-server against nginx serving the
# same bytes, both loaded by wrk (2 threads, 64 keep-alive connections) in one run.
# Prints req/s, p50 and p99 latency, each server's CPU time per request, and the ratios
# utcell/nginx. Only 127.0.0.1; both servers are stopped on exit.
#   tests/bench/http_vs_nginx.sh [-d SECONDS] [-w SECONDS] [-r ROUNDS] [-t healthz|cscan]
#                                [UTCELL_BINARY]
#     -d  measured duration per server (default 10)
#     -r  rounds, the two servers alternating (default 1): one line of ratios per round
#     -w  warm-up duration per server, not measured (default 2)
#     -t  target: healthz (default) or cscan (a small scan job is run first; its stored
#         cscan.png is fetched from utcell and from nginx serving the same file)
#     UTCELL_BINARY  default build/release/server/utcell-server
# Needs nginx (package nginx-light), wrk and curl: scripts/install-deps.sh --bench.
set -euo pipefail

duration=10
warmup=2
rounds=1
target=healthz
usage() { sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
while getopts "d:w:r:t:h" opt; do
  case "$opt" in
    d) duration=$OPTARG ;;
    r) rounds=$OPTARG ;;
    w) warmup=$OPTARG ;;
    t) target=$OPTARG ;;
    *) usage ;;
  esac
done
shift $((OPTIND - 1))
[ $# -le 1 ] || usage
[[ "$duration" =~ ^[1-9][0-9]*$ && "$duration" -le 600 ]] ||
  { echo "http_vs_nginx: -d wants 1..600 seconds, got '$duration'" >&2; exit 2; }
[[ "$target" == healthz || "$target" == cscan ]] ||
  { echo "http_vs_nginx: -t wants healthz or cscan, got '$target'" >&2; exit 2; }
[[ "$rounds" =~ ^[1-9][0-9]*$ && "$rounds" -le 20 ]] ||
  { echo "http_vs_nginx: -r wants 1..20 rounds, got '$rounds'" >&2; exit 2; }
[[ "$warmup" =~ ^[0-9]+$ && "$warmup" -le 60 ]] ||
  { echo "http_vs_nginx: -w wants 0..60 seconds, got '$warmup'" >&2; exit 2; }

repo=$(cd "$(dirname "$0")/../.." && pwd)
binary=${1:-$repo/build/release/server/utcell-server}
[ -x "$binary" ] || { echo "http_vs_nginx: no executable at $binary (build it first)" >&2; exit 1; }
for tool in nginx wrk curl; do
  command -v "$tool" >/dev/null || [ -x "/usr/sbin/$tool" ] ||
    { echo "http_vs_nginx: $tool not found (scripts/install-deps.sh --bench)" >&2; exit 1; }
done
nginx_bin=$(command -v nginx || echo /usr/sbin/nginx)

threads=2
connections=64
body='{"status":"ok"}'

tmp=$(mktemp -d "${TMPDIR:-/tmp}/http_vs_nginx.XXXXXX")
utcell_pid=""
nginx_pid=""
stop() {  # stop PID: SIGTERM, then SIGKILL after 5 s
  local pid=$1
  [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null || return 0
  kill -TERM "$pid" 2>/dev/null || true
  for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
  kill -KILL "$pid" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
}
cleanup() {
  stop "$utcell_pid"
  stop "$nginx_pid"
  rm -rf "$tmp"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# --- utcell: --port 0, the port comes from its "listening on" line --------------------
"$binary" --bind 127.0.0.1 --port 0 --db "$tmp/utcell.db" >"$tmp/utcell.out" \
  2>"$tmp/utcell.err" &
utcell_pid=$!
utcell_port=""
for _ in $(seq 100); do
  utcell_port=$(sed -n 's#^listening on http://127\.0\.0\.1:\([0-9][0-9]*\)$#\1#p' \
    "$tmp/utcell.out")
  [ -n "$utcell_port" ] && break
  kill -0 "$utcell_pid" 2>/dev/null || break
  sleep 0.1
done
if [ -z "$utcell_port" ]; then
  echo "http_vs_nginx: utcell-server did not start within 10 s:" >&2
  cat "$tmp/utcell.err" >&2
  exit 1
fi

# --- what is fetched ------------------------------------------------------------------
mkdir -p "$tmp/www" "$tmp/nginx"
utcell_path=/healthz
nginx_path=/healthz
ctype_want=application/json
if [ "$target" = cscan ]; then
  command -v jq >/dev/null || { echo "http_vs_nginx: -t cscan needs jq" >&2; exit 1; }
  u="http://127.0.0.1:$utcell_port/api/v1"
  part=$(curl -fsS -H 'Content-Type: application/json' "$u/parts" -d '{"name": "box",
    "material": "pmma", "shape": {"type": "semi_enclosed_box", "length_mm": 520,
    "width_mm": 500, "height_mm": 400, "thickness_mm": 12}, "defects": [{"type": "disc",
    "surface": "x+", "center_mm": [250, 200], "diameter_mm": 5, "depth_mm": 0,
    "transmission": 0}]}' | jq -r .id)
  job=$(curl -fsS -H 'Content-Type: application/json' "$u/jobs" -d "{\"mode\":
    \"through_transmission\", \"part_id\": \"$part\", \"scan\": {\"surface\": \"x+\",
    \"region_mm\": {\"u\": [200, 300], \"v\": [170, 230]}, \"step_pitch_mm\": 0.5,
    \"sampling_pitch_mm\": 0.5}}" | jq -r .id)
  for _ in $(seq 1200); do
    state=$(curl -fsS "$u/jobs/$job" | jq -r .state)
    case "$state" in completed|failed|cancelled) break ;; esac
    sleep 0.1
  done
  [ "$state" = completed ] || { echo "http_vs_nginx: scan job $state" >&2; exit 1; }
  utcell_path=/api/v1/jobs/$job/cscan.png
  nginx_path=/cscan.png
  ctype_want=image/png
  curl -fsS -o "$tmp/www/cscan.png" "http://127.0.0.1:$utcell_port$utcell_path"
  chmod 644 "$tmp/www/cscan.png"
  body=$(sha256sum <"$tmp/www/cscan.png")
fi

# --- nginx: own config and prefix in $tmp, master in the foreground -------------------
# The workers drop to "nobody" when run as root, so the document root is world-readable.
printf '%s' '{"status":"ok"}' >"$tmp/www/healthz"
chmod 755 "$tmp" "$tmp/www"
chmod 644 "$tmp/www/healthz"
start_nginx() {  # start_nginx PORT: 0 when it serves, 1 when the port is taken
  local port=$1
  cat >"$tmp/nginx/nginx.conf" <<EOF
daemon off;
master_process on;
worker_processes $threads;
pid $tmp/nginx/nginx.pid;
error_log $tmp/nginx/error.log warn;
events { worker_connections 1024; }
http {
  # As an operator serves static files: sendfile, headers and the file's start in one
  # packet (tcp_nopush), the open file and its metadata kept (open_file_cache).
  sendfile on;
  tcp_nopush on;
  tcp_nodelay on;
  open_file_cache max=1000 inactive=60s;
  open_file_cache_valid 60s;
  open_file_cache_errors on;
  access_log off;
  server_tokens off;
  etag off;
  keepalive_requests 100000000;
  keepalive_timeout 75s;
  client_body_temp_path $tmp/nginx/body;
  proxy_temp_path $tmp/nginx/proxy;
  fastcgi_temp_path $tmp/nginx/fastcgi;
  uwsgi_temp_path $tmp/nginx/uwsgi;
  scgi_temp_path $tmp/nginx/scgi;
  types { }
  server {
    listen 127.0.0.1:$port;
    root $tmp/www;
    location = /healthz { default_type application/json; }
    location = /cscan.png { default_type image/png; }
  }
}
EOF
  "$nginx_bin" -p "$tmp/nginx" -e "$tmp/nginx/error.log" -c "$tmp/nginx/nginx.conf" \
    >"$tmp/nginx/stdout" 2>&1 &
  nginx_pid=$!
  for _ in $(seq 50); do
    if curl -fsS -o /dev/null "http://127.0.0.1:$port/healthz" 2>/dev/null; then return 0; fi
    kill -0 "$nginx_pid" 2>/dev/null || break
    sleep 0.1
  done
  stop "$nginx_pid"
  nginx_pid=""
  return 1
}
nginx_port=""
for port in $((20000 + RANDOM % 20000)) $((20000 + RANDOM % 20000)) \
  $((20000 + RANDOM % 20000)); do
  if start_nginx "$port"; then nginx_port=$port; break; fi
done
if [ -z "$nginx_port" ]; then
  echo "http_vs_nginx: nginx did not start:" >&2
  cat "$tmp/nginx/error.log" "$tmp/nginx/stdout" >&2 2>/dev/null || true
  exit 1
fi

# --- same answer from both ---------------------------------------------------------------
for pair in "$utcell_port$utcell_path" "$nginx_port$nginx_path"; do
  curl -fsS -D "$tmp/headers" -o "$tmp/got" "http://127.0.0.1:$pair"
  if [ "$target" = cscan ]; then got=$(sha256sum <"$tmp/got"); else got=$(cat "$tmp/got"); fi
  ctype=$(tr -d '\r' <"$tmp/headers" | sed -n 's/^[Cc]ontent-[Tt]ype: *//p')
  if [ "$got" != "$body" ] || [ "$ctype" != "$ctype_want" ]; then
    echo "http_vs_nginx: 127.0.0.1:$pair answered other bytes or '$ctype'" >&2
    exit 1
  fi
done

# --- load ----------------------------------------------------------------------------------
# to_ms VALUE: wrk prints latencies as 812.00us, 1.53ms, 2.01s or 1.00m.
to_ms() {
  awk -v v="$1" 'BEGIN {
    n = v + 0; u = v; sub(/^[0-9.]+/, "", u)
    if (u == "us") n /= 1000; else if (u == "s") n *= 1000; else if (u == "m") n *= 60000;
    else if (u != "ms") { print "nan"; exit 1 }
    printf "%.3f", n }'
}
# cpu_ticks PID: user + system CPU of PID and its children (nginx's workers), in clock
# ticks.
cpu_ticks() {
  local total=0 pid
  for pid in "$1" $(pgrep -P "$1" || true); do
    total=$((total + $(awk '{print $14 + $15}' "/proc/$pid/stat" 2>/dev/null || echo 0)))
  done
  echo "$total"
}
ticks_per_s=$(getconf CLK_TCK)
# run_wrk NAME PORT PATH PID: sets rps_NAME p50_NAME p99_NAME errors_NAME, and cpu_NAME,
# the server's CPU time per request in µs over the measured run (the machine's other
# load does not enter it, its speed does).
run_wrk() {
  local name=$1 port=$2 out="$tmp/wrk.$1"
  local url="http://127.0.0.1:$port$3"
  if [ "$warmup" -gt 0 ]; then
    timeout $((warmup + 30)) wrk -t "$threads" -c "$connections" -d "${warmup}s" "$url" \
      >/dev/null
  fi
  local ticks0 ticks1
  ticks0=$(cpu_ticks "$4")
  timeout $((duration + 30)) wrk -t "$threads" -c "$connections" -d "${duration}s" \
    --latency "$url" >"$out"
  ticks1=$(cpu_ticks "$4")
  local rps p50 p99 non2xx sock requests
  requests=$(awk '/ requests in / {print $1}' "$out")
  printf -v "cpu_$name" '%s' "$(awk -v t=$((ticks1 - ticks0)) -v hz="$ticks_per_s" \
    -v n="${requests:-0}" 'BEGIN { if (n > 0) printf "%.2f", 1e6 * t / hz / n; else print "nan" }')"
  rps=$(awk '/^Requests\/sec:/ {print $2}' "$out")
  p50=$(awk '/^ +50% / {print $2}' "$out")
  p99=$(awk '/^ +99% / {print $2}' "$out")
  non2xx=$(awk '/Non-2xx or 3xx responses:/ {print $NF}' "$out")
  sock=$(awk '/Socket errors:/ {sub(/^ *Socket errors: */, ""); print}' "$out")
  if [ -z "$rps" ] || [ -z "$p99" ] || [ -z "$p50" ]; then
    echo "http_vs_nginx: could not parse wrk output for $name:" >&2
    cat "$out" >&2
    exit 1
  fi
  printf -v "rps_$name" '%s' "$rps"
  printf -v "p50_$name" '%s' "$(to_ms "$p50")"
  printf -v "p99_$name" '%s' "$(to_ms "$p99")"
  printf -v "errors_$name" '%s' \
    "${non2xx:+non-2xx $non2xx}${non2xx:+${sock:+; }}${sock:+socket $sock}"
}

echo "GET $utcell_path ($(stat -c %s "$tmp/www/${nginx_path#/}") bytes), wrk -t$threads -c$connections -d${duration}s --latency" \
  "(warm-up ${warmup}s), 127.0.0.1, $(nproc) cores shared by servers and wrk"
echo "utcell: $binary (port $utcell_port; default io/handler threads)"
echo "nginx:  $("$nginx_bin" -v 2>&1 | sed 's/^nginx version: //') (port $nginx_port;" \
  "$threads workers, static file, sendfile on, tcp_nopush on, open_file_cache)"
report() {  # report ROUND: the table and the ratios of the last two runs
  echo
  printf '%-8s %12s %10s %10s %14s  %s\n' server "req/s" "p50 ms" "p99 ms" \
    "CPU us/req" errors
  printf '%-8s %12.0f %10.3f %10.3f %14s  %s\n' utcell "$rps_utcell" "$p50_utcell" \
    "$p99_utcell" "$cpu_utcell" "${errors_utcell:-none}"
  printf '%-8s %12.0f %10.3f %10.3f %14s  %s\n' nginx "$rps_nginx" "$p50_nginx" \
    "$p99_nginx" "$cpu_nginx" "${errors_nginx:-none}"
  awk -v ru="$rps_utcell" -v rn="$rps_nginx" -v pu="$p99_utcell" -v pn="$p99_nginx" \
    -v cu="$cpu_utcell" -v cn="$cpu_nginx" -v round="$1" -v rounds="$rounds" 'BEGIN {
    prefix = rounds > 1 ? "round " round ": " : ""
    printf "%sutcell/nginx: req/s %.2f, p99 %.2f, CPU per request %.2f", prefix,
      ru / rn, pu / pn, (cn > 0 ? cu / cn : 0)
    print " (higher req/s, lower p99 and CPU are better)" }'
}
# With several rounds the order alternates (utcell first, then nginx first), so that a
# drift of the machine's load falls on both.
errors=""
for round in $(seq "$rounds"); do
  if [ $((round % 2)) -eq 1 ]; then
    run_wrk utcell "$utcell_port" "$utcell_path" "$utcell_pid"
    run_wrk nginx "$nginx_port" "$nginx_path" "$nginx_pid"
  else
    run_wrk nginx "$nginx_port" "$nginx_path" "$nginx_pid"
    run_wrk utcell "$utcell_port" "$utcell_path" "$utcell_pid"
  fi
  report "$round"
  errors="$errors${errors_utcell}${errors_nginx}"
done
if [ -n "$errors" ]; then exit 3; fi
