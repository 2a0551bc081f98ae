#!/usr/bin/env bash
# The API contract, checked by tools the project did not write (issue 26):
#   tests/contract/run.sh [SERVER]   (default build/release/server/utcell-server)
# 1. installs the pinned @redocly/cli and dredd (package-lock.json) with npm ci
#    into a cache folder keyed by the lock file's hash: a warm run installs nothing;
# 2. starts SERVER on 127.0.0.1 --port 0 with a temporary database;
# 3. lints the served /api/v1/openapi.json with redocly: 0 errors, 0 warnings;
# 4. runs dredd against the server: every documented example is sent and each
#    answer is checked against its documented status and schema (hooks.js makes
#    the part and the finished scan the examples need);
# 5. stops the server, always. Everything talks to 127.0.0.1 only and is bounded
#    in time (CONTRACT_TIMEOUT_S for dredd, default 300 s).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
server="${1:-$root/build/release/server/utcell-server}"
[ -x "$server" ] || { echo "contract: no server binary at $server" >&2; exit 2; }

# @redocly/cli 2.77.0 declares node >= 20.19 (or >= 22.12).
if ! node -e 'const [a, b] = process.versions.node.split(".").map(Number);
               process.exit(a > 22 || (a === 22 && b >= 12) || (a === 20 && b >= 19) ? 0 : 1)'; then
  echo "contract: @redocly/cli 2.77.0 needs Node.js >= 20.19; found $(node --version)" >&2
  exit 2
fi

key="$(sha256sum "$here/package-lock.json" | cut -c1-16)"
cache="${XDG_CACHE_HOME:-${HOME:-/tmp}/.cache}/utcell-contract/$key"
mkdir -p "$(dirname "$cache")"
# One install at a time (other work trees share the cache).
exec 9>"$cache.lock"
flock -w 900 9 || { echo "contract: $cache.lock is held" >&2; exit 1; }
if [ ! -f "$cache/.installed" ]; then
  echo "contract: npm ci into $cache"
  rm -rf "$cache"
  mkdir -p "$cache"
  cp "$here/package.json" "$here/package-lock.json" "$cache/"
  (cd "$cache" && timeout 600 npm ci --no-audit --no-fund --loglevel=error)
  touch "$cache/.installed"
fi
flock -u 9
bin="$cache/node_modules/.bin"
export NODE_PATH="$cache/node_modules"
# No telemetry and no update checks: past the install, nothing leaves 127.0.0.1.
export REDOCLY_TELEMETRY=off REDOCLY_SUPPRESS_UPDATE_NOTICE=true NO_UPDATE_NOTIFIER=1

work="$(mktemp -d)"
server_pid=""
cleanup() {
  if [ -n "$server_pid" ] && kill -0 "$server_pid" 2>/dev/null; then
    kill -TERM "$server_pid" 2>/dev/null || true
    for _ in $(seq 100); do kill -0 "$server_pid" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$server_pid" 2>/dev/null || true
    wait "$server_pid" 2>/dev/null || true
  fi
  rm -rf "$work"
}
trap cleanup EXIT

# With a token and --auth-reads every route but /healthz checks it, so that
# the documented 401s can be asked for; one worker and a short queue let
# hooks.js hold a job queued (409s) and fill the queue (503); a small body
# limit makes the 413 cheap.
export CONTRACT_TOKEN="contract-$RANDOM$RANDOM"
export CONTRACT_MAX_QUEUED=32
export CONTRACT_MAX_BODY=65536
"$server" --bind 127.0.0.1 --port 0 --db "$work/utcell.db" --token "$CONTRACT_TOKEN" \
  --auth-reads --workers 1 --max-queued-jobs "$CONTRACT_MAX_QUEUED" \
  --max-body-bytes "$CONTRACT_MAX_BODY" >"$work/server.out" 2>"$work/server.err" &
server_pid=$!
url=""
for _ in $(seq 300); do
  url="$(grep -o -m1 'listening on http://127\.0\.0\.1:[0-9]*' "$work/server.out" | sed 's/^listening on //' || true)"
  [ -n "$url" ] && break
  kill -0 "$server_pid" 2>/dev/null || break
  sleep 0.1
done
if [ -z "$url" ]; then
  echo "contract: the server did not start" >&2
  cat "$work/server.err" >&2
  exit 1
fi
echo "contract: server at $url"
curl -fsS --max-time 10 -H "Authorization: Bearer $CONTRACT_TOKEN" \
  "$url/api/v1/openapi.json" -o "$work/openapi.json"
export CONTRACT_OPENAPI="$work/openapi.json"

echo "=== contract: redocly lint (0 errors, 0 warnings)"
status=0
timeout 120 "$bin/redocly" lint --config "$here/redocly.yaml" "$work/openapi.json" \
  --format=stylish >"$work/lint.txt" 2>&1 || status=$?
timeout 120 "$bin/redocly" lint --config "$here/redocly.yaml" "$work/openapi.json" \
  --format=json >"$work/lint.json" 2>/dev/null || true
cat "$work/lint.txt"
if ! node -e '
  const r = JSON.parse(require("fs").readFileSync(process.argv[1], "utf8"));
  console.log(`contract: redocly lint: ${r.totals.errors} errors, ${r.totals.warnings} warnings`);
  process.exit(r.totals.errors === 0 && r.totals.warnings === 0 ? 0 : 1);' "$work/lint.json" ||
   [ "$status" -ne 0 ]; then
  echo "contract: redocly lint failed" >&2
  exit 1
fi

echo "=== contract: dredd"
node "$here/to-openapi30.js" "$work/openapi.json" "$work/openapi30.json"
timeout "${CONTRACT_TIMEOUT_S:-300}" "$bin/dredd" "$work/openapi30.json" "$url" \
  --hookfiles="$here/hooks.js" --language=nodejs --loglevel=warning --color=false \
  2>&1 | tee "$work/dredd.txt"
dredd_status=${PIPESTATUS[0]}
# "complete: 214 passing, 0 failing, 0 errors, 2 skipped, 216 total"
counts="$(grep -a -o -m1 'complete: [0-9]* passing, [0-9]* failing, [0-9]* errors, [0-9]* skipped' \
  "$work/dredd.txt" || true)"
read -r passed failed errors skipped < <(echo "$counts" | tr -cs '0-9' ' ' | sed 's/^ //') || true
echo "contract: ${passed:-0} passed, $(( ${failed:-0} + ${errors:-0} )) failed, ${skipped:-0} skipped"
if [ "$dredd_status" -ne 0 ] || [ -z "$counts" ] || [ "${failed:-1}" -ne 0 ] || [ "${errors:-1}" -ne 0 ]; then
  echo "contract: dredd failed ($dredd_status); the server's log:" >&2
  tail -20 "$work/server.err" >&2
  exit 1
fi
