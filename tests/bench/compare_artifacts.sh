#!/usr/bin/env bash
# Runs the paper's box scan (seed 000 §5.2: the x+ wall of the PMMA box, 200 x 100 mm
# at 0.5 mm, 80 601 A-scans) and its tube scan (tests/bench/scan_tube.sh's tube at
# 0.75 mm, -l LENGTH mm of its length) on two server binaries, and compares what the
# jobs stored: every artifact's etag (job_artifacts), the JSON artifacts that carry
# timings or the job id with those members removed, the scan's acquisition settings,
# and a hash of the scan file's records and samples. Prints one line per artifact and
# exits 1 when anything differs: a refactoring that must leave the results bit for bit
# is checked with it.
#   tests/bench/compare_artifacts.sh [-l LENGTH_MM] OLD_BINARY NEW_BINARY
# Only 127.0.0.1; each server is stopped when its jobs are done. Needs curl, jq and
# sqlite3 (scripts/install-deps.sh --bench).
set -euo pipefail

length=250
while getopts "l:h" opt; do
  case "$opt" in
    l) length=$OPTARG ;;
    *) sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2 ;;
  esac
done
shift $((OPTIND - 1))
[ $# -eq 2 ] || { sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
[[ "$length" =~ ^[1-9][0-9]*$ && "$length" -le 1400 ]] ||
  { echo "compare_artifacts: -l wants 1..1400 mm" >&2; exit 2; }
for tool in curl jq sqlite3; do
  command -v "$tool" >/dev/null || { echo "compare_artifacts: $tool not found" >&2; exit 1; }
done

tmp=$(mktemp -d "${TMPDIR:-/tmp}/compare_artifacts.XXXXXX")
pid=""
stop_server() {
  if [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null; then
    kill -TERM "$pid" 2>/dev/null || true
    for _ in $(seq 200); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$pid" 2>/dev/null || true
  fi
  pid=""
}
trap 'stop_server; rm -rf "$tmp"' EXIT
trap 'exit 130' INT TERM

# post URL BODY: the reply's id, or exit naming the reply.
post() {
  local reply
  reply=$(curl -s -H 'Content-Type: application/json' "$1" -d "$2")
  jq -er .id <<<"$reply" || { echo "compare_artifacts: refused: $reply" >&2; exit 1; }
}

wait_job() {
  local state deadline=$(( $(date +%s) + 1800 ))
  while :; do
    state=$(curl -sf "$base/jobs/$1" | jq -r .state)
    case "$state" in
      completed) return 0 ;;
      failed|cancelled) echo "compare_artifacts: job $1 $state" >&2; curl -s "$base/jobs/$1" >&2; exit 1 ;;
    esac
    [ "$(date +%s)" -lt "$deadline" ] || { echo "compare_artifacts: job $1 timed out" >&2; exit 1; }
    sleep 0.2
  done
}

# run NAME BINARY: both jobs on a fresh database in $tmp/NAME; prints their ids.
run() {
  local dir="$tmp/$1"
  mkdir -p "$dir"
  "$2" --port 0 --db "$dir/utcell.db" >"$dir/stdout" 2>"$dir/stderr" &
  pid=$!
  local port=""
  for _ in $(seq 300); do
    port=$(sed -n 's|^listening on http://127.0.0.1:\([0-9]*\).*|\1|p' "$dir/stdout")
    [ -n "$port" ] && break
    sleep 0.1
  done
  [ -n "$port" ] || { echo "compare_artifacts: $2 did not start" >&2; cat "$dir/stderr" >&2; exit 1; }
  base="http://127.0.0.1:$port/api/v1"
  local box tube u0 u1=1450
  box=$(post "$base/parts" '{"name": "PMMA box", "material": "pmma",
    "shape": {"type": "semi_enclosed_box", "length_mm": 520, "width_mm": 500,
              "height_mm": 400, "thickness_mm": 12},
    "defects": [{"type": "disc", "surface": "x+", "center_mm": [200, 200],
                 "diameter_mm": 5, "depth_mm": 6, "transmission": 0},
                {"type": "disc", "surface": "x+", "center_mm": [300, 180],
                 "diameter_mm": 15, "depth_mm": 6, "transmission": 0}]}')
  tube=$(post "$base/parts" '{"name": "GFRP tube", "material": "gfrp",
    "shape": {"type": "tube", "outer_diameter_mm": 250, "thickness_mm": 25,
              "length_mm": 1500, "open_ends": 1},
    "defects": [{"type": "flat_bottom_hole", "surface": "outer", "center_mm": [1300, 100],
                 "diameter_mm": 3, "depth_mm": 10},
                {"type": "flat_bottom_hole", "surface": "outer", "center_mm": [1350, 500],
                 "diameter_mm": 5, "depth_mm": 10}]}')
  u0=$((u1 - length))
  local box_job tube_job
  box_job=$(post "$base/jobs" "$(jq -n --arg part "$box" '{
    mode: "through_transmission", part_id: $part,
    scan: {surface: "x+", region_mm: {u: [150, 350], v: [150, 250]}, pattern: "zigzag",
           scan_axis: "u", step_pitch_mm: 0.5, sampling_pitch_mm: 0.5, speed_mm_per_s: 50},
    cell: {preset: "dual_staubli", master_tool: "extension_arm"},
    ultrasound: {probe: {frequency_mhz: 2.25, element_diameter_mm: 12.7, bandwidth: 0.6},
                 water_path_mm: "optimal", gain_db: 20, sample_rate_mhz: 50,
                 record_length_us: 20},
    emulation: {clock: "fast", seed: 1}}')")
  wait_job "$box_job"
  tube_job=$(post "$base/jobs" "$(jq -n --arg part "$tube" --argjson u0 "$u0" --argjson u1 "$u1" '{
    mode: "through_transmission", part_id: $part,
    scan: {surface: "outer", region_mm: {u: [$u0, $u1], v: [0, 785.3981633974483]},
           pattern: "zigzag", scan_axis: "u", step_pitch_mm: 0.75, sampling_pitch_mm: 0.75,
           speed_mm_per_s: 50},
    ultrasound: {probe: {frequency_mhz: 2.25, element_diameter_mm: 12.7, bandwidth: 0.6},
                 water_path_mm: "optimal", gain_db: 30, sample_rate_mhz: 50,
                 record_length_us: 20},
    emulation: {clock: "fast", seed: 1}}')")
  wait_job "$tube_job"
  stop_server
  echo "$box_job $tube_job"
}

# digest DIR JOB ROLE: one line per artifact ("ROLE NAME DIGEST") and one for the
# scan file's records and samples.
digest() {
  local db="$1/utcell.db" job=$2 role=$3 name etag
  while IFS='|' read -r name etag; do
    case "$name" in
      report.json|acquisition.json|imaging.json)
        # Timings, resident sizes and the job id differ from run to run.
        etag=$(sqlite3 "$db" "select cast(data as text) from job_artifacts where job_id = '$job' and name = '$name'" |
          jq -S 'del(.timing_s, .timing, .rss_bytes, .job_id)' | sha256sum | cut -c1-16) ;;
      cscan*.png) continue ;;  # carries the job id in its caption
    esac
    echo "$role $name $etag"
  done < <(sqlite3 "$db" "select name, etag from job_artifacts where job_id = '$job' order by name")
  local scan="$1/utcell.db.scans/$job.db"
  echo "$role settings_json $(sqlite3 "$scan" "select settings_json from scans" | sha256sum | cut -c1-16)"
  echo "$role records+samples $(sqlite3 "$scan" \
    "select c.first_record, c.record_count, hex(sha3(c.records)), hex(sha3(s.data))
     from scan_chunks c join scan_samples s on s.chunk_id = c.id order by c.first_record" |
    sha256sum | cut -c1-16)"
}

read -r old_box old_tube < <(run old "$1")
read -r new_box new_tube < <(run new "$2")
{ digest "$tmp/old" "$old_box" box; digest "$tmp/old" "$old_tube" tube; } >"$tmp/old.txt"
{ digest "$tmp/new" "$new_box" box; digest "$tmp/new" "$new_tube" tube; } >"$tmp/new.txt"
if diff "$tmp/old.txt" "$tmp/new.txt" >"$tmp/diff.txt"; then
  sed 's/^/same: /' "$tmp/new.txt"
  echo "compare_artifacts: every artifact bit for bit the same"
else
  cat "$tmp/diff.txt"
  echo "compare_artifacts: artifacts differ" >&2
  exit 1
fi
