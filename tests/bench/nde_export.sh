#!/usr/bin/env bash
# The NDE export of seed 000's tube at 3D-scan scale (the scan of scan_tube.sh: GFRP
# tube OD 250, wall 25, all round over 250 mm at 0.75 mm, about 349 k A-scans of 1000
# samples) on a real server: the scan is run first, then GET export.nde is fetched with
# curl into the same directory. Reports the export's wall time (request to last byte),
# the file's size and its ratio to the A-scans' raw bytes, the server's RSS before the
# export and its peak during it (VmRSS sampled every 10 ms), the server's CPU time for
# it (user + system: the figure a shared machine does not change), and, in the same run, dd
# writing the same number of bytes into the same directory, with and without
# fdatasync: the floor. Only 127.0.0.1; the server is stopped on exit.
#   tests/bench/nde_export.sh [-l LENGTH_MM] [-k] [UTCELL_BINARY]
#     -l  scanned length along the tube axis (default 250)
#     -k  keep the temporary directory (database and .nde) for inspection
#     UTCELL_BINARY  default build/release/server/utcell-server
# Needs curl and jq: scripts/install-deps.sh --bench.
set -euo pipefail

length=250
keep=0
usage() { sed -n '2,15p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
while getopts "l:kh" opt; do
  case "$opt" in
    l) length=$OPTARG ;;
    k) keep=1 ;;
    *) usage ;;
  esac
done
shift $((OPTIND - 1))
[ $# -le 1 ] || usage
[[ "$length" =~ ^[1-9][0-9]*$ && "$length" -le 1400 ]] ||
  { echo "nde_export: -l wants 1..1400 mm, got '$length'" >&2; exit 2; }

repo=$(cd "$(dirname "$0")/../.." && pwd)
binary=${1:-$repo/build/release/server/utcell-server}
[ -x "$binary" ] || { echo "nde_export: no executable at $binary (build it first)" >&2; exit 1; }
for tool in curl jq dd; do
  command -v "$tool" >/dev/null ||
    { echo "nde_export: $tool not found (scripts/install-deps.sh --bench)" >&2; exit 1; }
done

tmp=$(mktemp -d "${TMPDIR:-/tmp}/nde_export.XXXXXX")
prog=nde_export
# shellcheck source=tests/bench/tube_lib.sh
. "$repo/tests/bench/tube_lib.sh"
sampler=""
cleanup() {
  [ -n "$sampler" ] && kill "$sampler" 2>/dev/null || true
  tube_stop_server
  if [ "$keep" = 1 ]; then echo "kept $tmp" >&2; else rm -rf "$tmp"; fi
}
trap cleanup EXIT
trap 'exit 130' INT TERM

tube_start_server
part=$(tube_create_part)
reply=$(curl -s -H 'Content-Type: application/json' "$base/jobs" -d "$(tube_job_body "$part" "$length")")
id=$(jq -r .id <<<"$reply")
[ "$id" != null ] || { echo "nde_export: job refused: $reply" >&2; exit 1; }
deadline=$(( $(date +%s) + 7200 ))
while :; do
  state=$(curl -sf "$base/jobs/$id" | jq -r .state)
  case "$state" in completed|failed|cancelled) break ;; esac
  [ "$(date +%s)" -lt "$deadline" ] || { echo "nde_export: timed out in $state" >&2; exit 1; }
  sleep 1
done
[ "$state" = completed ] || { echo "nde_export: job $state" >&2; exit 1; }
records=$(curl -sf "$base/jobs/$id/report" | jq -r .acquisition.records)

# The server's RSS every 10 ms while the export runs (bash builtins only).
sample_rss() {
  local key value rest
  while [ -r "/proc/$pid/status" ]; do
    while read -r key value rest; do
      if [ "$key" = VmRSS: ]; then echo "$value"; break; fi
    done <"/proc/$pid/status" 2>/dev/null || break
    sleep 0.01
  done
}
rss_before=$(sed -n 's/^VmRSS:[[:space:]]*\([0-9]*\) kB/\1/p' "/proc/$pid/status")
sample_rss >"$tmp/rss.log" &
sampler=$!
c0=$(cpu_ticks)
t0=$(date +%s.%N)
code=$(curl -s -o "$tmp/tube.nde" -w '%{http_code}' "$base/jobs/$id/export.nde")
t1=$(date +%s.%N)
c1=$(cpu_ticks)
load=$(cut -d' ' -f1 /proc/loadavg)
kill "$sampler" 2>/dev/null || true
wait "$sampler" 2>/dev/null || true
sampler=""
[ "$code" = 200 ] || { echo "nde_export: export answered $code: $(cat "$tmp/tube.nde")" >&2; exit 1; }
rss_peak=$(sort -n "$tmp/rss.log" | tail -1)
bytes=$(stat -c %s "$tmp/tube.nde")

# The floor: the same bytes through dd into the same directory.
mib=$(( (bytes + 1048575) / 1048576 ))
d0=$(date +%s.%N)
dd if=/dev/zero of="$tmp/dd.bin" bs=1M count="$mib" conv=fdatasync status=none
d1=$(date +%s.%N)
rm -f "$tmp/dd.bin"
d2=$(date +%s.%N)
dd if=/dev/zero of="$tmp/dd.bin" bs=1M count="$mib" status=none
d3=$(date +%s.%N)
rm -f "$tmp/dd.bin"

awk -v n="$records" -v bytes="$bytes" -v t0="$t0" -v t1="$t1" -v d0="$d0" -v d1="$d1" \
    -v d2="$d2" -v d3="$d3" -v r0="$rss_before" -v r1="$rss_peak" \
    -v c0="$c0" -v c1="$c1" -v hz="$(getconf CLK_TCK)" -v load="$load" 'BEGIN {
  t = t1 - t0; raw = n * 1000 * 2;
  printf "NDE export of the tube scan, %d records\n", n;
  printf "  GET export.nde (write + stream)  %8.2f s   %.0f MB/s of file\n", t, bytes / t / 1e6;
  printf "  server CPU (user + system)        %8.2f s   (load average %s)\n", (c1 - c0) / hz, load;
  printf "  file                             %8.1f MiB  (%.2f of the A-scans raw %.1f MiB)\n",
         bytes / 1048576, bytes / raw, raw / 1048576;
  printf "  dd same bytes, fdatasync         %8.2f s   export / dd = %.1f\n", d1 - d0, t / (d1 - d0);
  printf "  dd same bytes, no sync           %8.2f s   export / dd = %.1f\n", d3 - d2, t / (d3 - d2);
  printf "  server RSS before / peak during  %8.1f / %.1f MiB  (+%.1f MiB)\n",
         r0 / 1024, r1 / 1024, (r1 - r0) / 1024;
}'
