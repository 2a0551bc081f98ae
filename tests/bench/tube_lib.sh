# The tube of seed 000 §5.3 at 3D-scan scale, as the bench scripts scan it
# (scan_tube.sh, nde_export.sh): sourced, not run. The caller sets `prog` (its
# name, for messages), `binary` and `tmp`; tube_start_server sets `pid`, `port`
# and `base`, and the caller's EXIT trap calls tube_stop_server.

# Starts the server on a free port of 127.0.0.1 with the database in $tmp and the
# extra arguments given; waits up to 30 s for it to listen.
tube_start_server() {
  "$binary" --port 0 --db "$tmp/tube.db" "$@" >"$tmp/stdout" 2>"$tmp/stderr" &
  pid=$!
  port=""
  for _ in $(seq 300); do
    port=$(sed -n 's|^listening on http://127.0.0.1:\([0-9]*\).*|\1|p' "$tmp/stdout")
    [ -n "$port" ] && break
    sleep 0.1
  done
  [ -n "$port" ] || { echo "$prog: server did not start" >&2; cat "$tmp/stderr" >&2; exit 1; }
  base="http://127.0.0.1:$port/api/v1"
}

# SIGTERM, up to 10 s for a clean stop, then SIGKILL.
tube_stop_server() {
  if [ -n "${pid:-}" ] && kill -0 "$pid" 2>/dev/null; then
    kill -TERM "$pid" 2>/dev/null || true
    for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$pid" 2>/dev/null || true
  fi
}

# Stores the GFRP tube (OD 250, wall 25, 1500 long, three flat-bottom holes) and
# prints its id.
tube_create_part() {
  local reply id
  reply=$(curl -s -H 'Content-Type: application/json' "$base/parts" -d '{
  "name": "GFRP tube of seed 000 §5.3", "material": "gfrp",
  "shape": {"type": "tube", "outer_diameter_mm": 250, "thickness_mm": 25,
            "length_mm": 1500, "open_ends": 1},
  "defects": [
    {"type": "flat_bottom_hole", "surface": "outer", "center_mm": [1300, 100], "diameter_mm": 3, "depth_mm": 10},
    {"type": "flat_bottom_hole", "surface": "outer", "center_mm": [1300, 300], "diameter_mm": 3, "depth_mm": 10},
    {"type": "flat_bottom_hole", "surface": "outer", "center_mm": [1350, 500], "diameter_mm": 5, "depth_mm": 10}
  ]}')
  id=$(jq -r .id <<<"$reply")
  [ "$id" != null ] || { echo "$prog: part refused: $reply" >&2; exit 1; }
  echo "$id"
}

# The scan job of the part $1: all round, the last $2 mm of the tube up to u =
# 1450, 0.75 mm step and sampling pitch, 1000 samples an A-scan.
tube_job_body() {
  local u1=1450
  jq -n --arg part "$1" --argjson u0 "$((u1 - $2))" --argjson u1 "$u1" '{
  mode: "through_transmission", part_id: $part,
  scan: {surface: "outer", region_mm: {u: [$u0, $u1], v: [0, 785.3981633974483]},
         pattern: "zigzag", scan_axis: "u", step_pitch_mm: 0.75,
         sampling_pitch_mm: 0.75, speed_mm_per_s: 50},
  ultrasound: {probe: {frequency_mhz: 2.25, element_diameter_mm: 12.7, bandwidth: 0.6},
               water_path_mm: "optimal", gain_db: 30, sample_rate_mhz: 50,
               record_length_us: 20},
  emulation: {clock: "fast", seed: 1}}'
}

# The server's user + system CPU time in clock ticks: unlike the wall time on a
# shared machine, it does not depend on what else runs.
cpu_ticks() { awk '{print $14 + $15}' "/proc/$pid/stat"; }
