#!/usr/bin/env bash
# Seed 000's tube at 3D-scan scale, end to end on a real server: GFRP tube OD 250, wall
# 25, scanned all round over 250 mm of its length at 0.75 mm step and sampling pitch
# (about 349 k A-scans of 1000 samples). Reports wall time from POST to completed, the
# time and A-scans/s of the scanning stage, bytes written, the server's peak RSS
# (overall, and per stage from samples every 10 ms), and, in the same run, dd
# writing the same number of bytes with fdatasync into the same directory: the
# floor. Only 127.0.0.1; the server is stopped on exit.
#   tests/bench/scan_tube.sh [-l LENGTH_MM] [-c none|zstd|bitpack] [-k] [UTCELL_BINARY]
#     -l  scanned length along the tube axis (default 250)
#     -c  A-scan sample compression of the server (default: the server's default)
#     -k  keep the temporary directory (database) for inspection
#     UTCELL_BINARY  default build/release/server/utcell-server
# Then, when built (target scan_store_replay), the storage path alone: the same
# chunks replayed through the storing thread's code into a fresh database in
# the same directory, against the same floor (tests/bench/scan_store_replay.cc).
# Needs curl, jq and sqlite3: scripts/install-deps.sh --bench.
set -euo pipefail

length=250
compression=""
keep=0
usage() { sed -n '2,15p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
while getopts "l:c:kh" opt; do
  case "$opt" in
    l) length=$OPTARG ;;
    c) compression=$OPTARG ;;
    k) keep=1 ;;
    *) usage ;;
  esac
done
shift $((OPTIND - 1))
[ $# -le 1 ] || usage
[[ "$length" =~ ^[1-9][0-9]*$ && "$length" -le 1400 ]] ||
  { echo "scan_tube: -l wants 1..1400 mm, got '$length'" >&2; exit 2; }
[[ -z "$compression" || "$compression" =~ ^(none|zstd|bitpack)$ ]] ||
  { echo "scan_tube: -c wants none, zstd or bitpack" >&2; exit 2; }

repo=$(cd "$(dirname "$0")/../.." && pwd)
binary=${1:-$repo/build/release/server/utcell-server}
[ -x "$binary" ] || { echo "scan_tube: no executable at $binary (build it first)" >&2; exit 1; }
for tool in curl jq sqlite3 dd; do
  command -v "$tool" >/dev/null ||
    { echo "scan_tube: $tool not found (scripts/install-deps.sh --bench)" >&2; exit 1; }
done

tmp=$(mktemp -d "${TMPDIR:-/tmp}/scan_tube.XXXXXX")
prog=scan_tube
# shellcheck source=tests/bench/tube_lib.sh
. "$repo/tests/bench/tube_lib.sh"
cleanup() {
  tube_stop_server
  if [ "$keep" = 1 ]; then echo "kept $tmp" >&2; else rm -rf "$tmp"; fi
}
trap cleanup EXIT
trap 'exit 130' INT TERM

args=()
[ -n "$compression" ] && args+=(--scan-compression "$compression")
tube_start_server "${args[@]}"
part=$(tube_create_part)
job_body=$(tube_job_body "$part" "$length")

# The server's RSS every 10 ms (bash builtins only: no process per sample),
# for each stage's peak: the memory aim is a peak that does not grow with the
# scan, and a stage's transient can be shorter than the polling below.
sample_rss() {
  local key value rest
  while [ -r "/proc/$pid/status" ]; do
    while read -r key value rest; do
      if [ "$key" = VmRSS: ]; then echo "$EPOCHREALTIME $value"; break; fi
    done <"/proc/$pid/status" 2>/dev/null || break
    sleep 0.01
  done
}
sample_rss >"$tmp/rss.log" &
sampler=$!

rss_idle=$(sed -n 's/^VmRSS:[[:space:]]*\([0-9]*\) kB/\1/p' "/proc/$pid/status")
t0=$(date +%s.%N)
reply=$(curl -s -H 'Content-Type: application/json' "$base/jobs" -d "$job_body")
id=$(jq -r .id <<<"$reply")
[ "$id" != null ] || { echo "scan_tube: job refused: $reply" >&2; exit 1; }
points=$(jq -r .estimate.points <<<"$reply")
# The server's estimate of the job's memory by stage (bytes above its own).
read -r est_plan est_setup est_scan est_image < <(jq -r '.estimate.memory |
  "\(.planning_bytes) \(.cell_setup_bytes) \(.scanning_bytes) \(.imaging_bytes)"' <<<"$reply")

ticks_per_s=$(getconf CLK_TCK)
cpu_post=$(cpu_ticks)
state=queued
t_scan=""
t_scan_end=""
t_imaging=""
deadline=$(( $(date +%s) + 3600 ))
while :; do
  job=$(curl -sf "$base/jobs/$id")
  state=$(jq -r .state <<<"$job")
  now=$(date +%s.%N)
  if [ "$state" = scanning ] && [ -z "$t_scan" ]; then
    t_scan=$now; cpu_scan=$(cpu_ticks)
  fi
  if [ -n "$t_scan" ] && [ -z "$t_scan_end" ] && [ "$state" != scanning ]; then
    t_scan_end=$now; cpu_scan_end=$(cpu_ticks)
  fi
  if [ "$state" = imaging ] && [ -z "$t_imaging" ]; then t_imaging=$now; fi
  case "$state" in completed|failed|cancelled) break ;; esac
  [ "$(date +%s)" -lt "$deadline" ] || { echo "scan_tube: timed out in $state" >&2; exit 1; }
  sleep 0.05
done
t1=$(date +%s.%N)
[ "$state" = completed ] || { echo "scan_tube: job $state: $(jq -c .error <<<"$job")" >&2; exit 1; }
cpu_end=$(cpu_ticks)
# A job shorter than the polling (a few mm of tube) can pass a stage unseen:
# it is then counted as ending where it was last seen.
if [ -z "$t_scan" ]; then t_scan=$t1; cpu_scan=$cpu_end; fi
if [ -z "$t_scan_end" ]; then t_scan_end=$t1; cpu_scan_end=$cpu_end; fi
rss_kb=$(sed -n 's/^VmHWM:[[:space:]]*\([0-9]*\) kB/\1/p' "/proc/$pid/status")
kill "$sampler" 2>/dev/null || true
wait "$sampler" 2>/dev/null || true
# Peak RSS (kB) of each stage, as the polling saw the stages change.
read -r rss_plan rss_scan rss_image < <(awk -v t0="$t0" -v ts="$t_scan" \
    -v ti="${t_imaging:-$t_scan_end}" -v t1="$t1" '
  $1 >= t0 && $1 < ts && $2 > p { p = $2 }
  $1 >= ts && $1 < ti && $2 > s { s = $2 }
  $1 >= ti && $1 <= t1 && $2 > i { i = $2 }
  END { printf "%d %d %d\n", p, s, i }' "$tmp/rss.log")

# The records live in the job's scan file (storage/scan_file.h).
scan_db="$tmp/tube.db.scans/$id.db"
[ -f "$scan_db" ] || scan_db="$tmp/tube.db"
read -r records chunks stored raw compression_used < <(sqlite3 -separator ' ' "$scan_db" \
  "SELECT records_stored, chunks, sample_bytes_stored, sample_bytes_raw, compression FROM scans WHERE job_id = '$id'")
# The acquisition's own account: wall and CPU time of the loop thread (board,
# pulser), of the workers (poses, A-scan synthesis, record conversion and
# sample encoding) and of the sink thread (SQLite).
read -r a_wall a_loop a_sink a_lwait a_swait a_rss0 a_rss1 a_nw a_wcpu a_wwait < <(sqlite3 "$tmp/tube.db" \
  "SELECT json_extract(j, '$.timing.wall_s'), json_extract(j, '$.timing.loop_cpu_s'),
          json_extract(j, '$.timing.sink_cpu_s'), json_extract(j, '$.timing.loop_wait_s'),
          json_extract(j, '$.timing.sink_wait_s'), json_extract(j, '$.rss_bytes.before'),
          json_extract(j, '$.rss_bytes.after'), json_extract(j, '$.timing.workers'),
          json_extract(j, '$.timing.worker_cpu_s'), json_extract(j, '$.timing.worker_wait_s')
   FROM (SELECT CAST(data AS TEXT) AS j FROM job_artifacts
         WHERE job_id = '$id' AND name = 'acquisition.json')" | tr '|' ' ')
record_bytes=$((records * 260))
bytes=$((stored + record_bytes))
db_bytes=$(stat -c %s "$tmp/tube.db")
scan_bytes=0
[ "$scan_db" = "$tmp/tube.db" ] || scan_bytes=$(stat -c %s "$scan_db")
wal_bytes=$(stat -c %s "$tmp/tube.db-wal" 2>/dev/null || echo 0)

# The floor: the same number of bytes through dd with fdatasync, same directory.
mib=$(( (bytes + 1048575) / 1048576 ))
dd_t0=$(date +%s.%N)
dd if=/dev/zero of="$tmp/dd.bin" bs=1M count="$mib" conv=fdatasync status=none
dd_t1=$(date +%s.%N)
rm -f "$tmp/dd.bin"

awk -v t0="$t0" -v t1="$t1" -v ts="$t_scan" -v te="$t_scan_end" -v n="$records" \
    -v pts="$points" -v bytes="$bytes" -v raw="$raw" -v stored="$stored" -v rb="$record_bytes" \
    -v dbb="$db_bytes" -v scb="$scan_bytes" -v wal="$wal_bytes" -v rss="$rss_kb" -v rp="$rss_plan" -v rs="$rss_scan" -v ri="$rss_image" -v r_idle="$rss_idle" \
    -v ep="$est_plan" -v eu="$est_setup" -v es="$est_scan" -v ei="$est_image" -v d0="$dd_t0" -v d1="$dd_t1" \
    -v comp="$compression_used" -v chunks="$chunks" -v ti="${t_imaging:-$t_scan_end}" \
    -v aw="$a_wall" -v al="$a_loop" -v as="$a_sink" -v alw="$a_lwait" -v asw="$a_swait" \
    -v r0="$a_rss0" -v r1="$a_rss1" -v nw="$a_nw" -v aws="$a_wcpu" -v aww="$a_wwait" -v c0="$cpu_post" -v cs="$cpu_scan" -v ce="$cpu_scan_end" -v c1="$cpu_end" -v hz="$ticks_per_s" 'BEGIN {
  total = t1 - t0; scan = te - ts; dd = d1 - d0;
  printf "tube scan, %d records planned, %d stored in %d chunks (samples: %s)\n", pts, n, chunks, comp;
  printf "  POST -> completed      %8.2f s\n", total;
  printf "  planning stage         %8.2f s   (POST -> scanning)\n", ts - t0;
  printf "  scanning stage         %8.2f s   %8.0f A-scans/s\n", scan, n / scan;
  printf "  imaging stage          %8.2f s\n", t1 - ti;
  printf "  end to end             %8.0f A-scans/s\n", n / total;
  printf "  server CPU             %8.2f s   (planning %.2f, scanning %.2f = %.1f us per A-scan, imaging %.2f)\n", (c1 - c0) / hz, (cs - c0) / hz, (ce - cs) / hz, 1e6 * (ce - cs) / hz / n, (c1 - ce) / hz;
  printf "  acquisition            %8.2f s   %8.0f A-scans/s\n", aw, n / aw;
  printf "    loop thread          CPU %.2f s (%.1f us/A-scan), waited for a buffer %.2f s\n", al, 1e6 * al / n, alw;
  printf "    %d workers            CPU %.2f s (%.1f us/A-scan), idle %.2f s (summed)\n", nw, aws, 1e6 * aws / n, aww;
  printf "    storing thread       CPU %.2f s (%.1f us/A-scan), idle %.2f s, busy %.2f s\n", as, 1e6 * as / n, asw, aw - asw;
  printf "  bytes written          %8.1f MB (samples %.1f MB of %.1f MB raw, records %.1f MB)\n", bytes / 1e6, stored / 1e6, raw / 1e6, rb / 1e6;
  printf "  database file          %8.1f MB (+ WAL %.1f MB), scan file %.1f MB\n", dbb / 1e6, wal / 1e6, scb / 1e6;
  printf "  peak RSS               %8.1f MiB (RSS %.1f MiB as the acquisition began, %.1f MiB as it ended)\n", rss / 1024, r0 / 1048576, r1 / 1048576;
  printf "    peak RSS by stage    planning %.1f MiB, scanning %.1f MiB, imaging %.1f MiB (idle server %.1f MiB)\n", rp / 1024, rs / 1024, ri / 1024, r_idle / 1024;
  printf "    estimate (POST)      planning %.1f MiB, cell set-up %.1f, scanning %.1f, imaging %.1f (above the idle server)\n", ep / 1048576, eu / 1048576, es / 1048576, ei / 1048576;
  printf "  dd floor (fdatasync)   %8.2f s   %8.1f MB/s\n", dd, bytes / 1e6 / dd;
  printf "  acquisition / dd floor %8.2f\n", aw / dd;
  printf "  storing busy / dd floor%8.2f   (the storing thread'"'"'s busy time: SQLite and the disk)\n", (aw - asw) / dd;
  printf "  scanning / dd floor    %8.2f\n", scan / dd;
  printf "  end to end / dd floor  %8.2f\n", total / dd;
}'

# The storage path alone, without the emulation's CPU on the same two cores.
replay=$(dirname "$binary")/../tests/bench/scan_store_replay
if [ -x "$replay" ]; then
  "$replay" "$scan_db" "$tmp" --job "$id"
  rm -rf "$tmp"/replay.db*
else
  echo "(no $replay: build the target scan_store_replay for the storage path alone)"
fi
