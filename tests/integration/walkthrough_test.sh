#!/usr/bin/env bash
# Runs the README's walkthrough against a real server and fails when one of its commands
# fails.
#   tests/integration/walkthrough_test.sh --server BINARY --readme README.md [--timeout S]
#                                         [--keep DIR]
# The walkthrough is every ```sh block under the "## Walkthrough" heading of the README
# (up to the next "## " heading), run in one bash with `set -euo pipefail`, in a
# temporary copy of the repository's examples/ directory, with U set to the server's
# address. The server listens on 127.0.0.1, a free port (--port 0) and a temporary
# database; it is stopped at the end in every case. Every wait is bounded.
# --keep DIR copies the walkthrough's files (its downloads included) into DIR after a
# successful run; README's picture is made so:
#   tests/integration/walkthrough_test.sh --server build/release/server/utcell-server \
#     --readme README.md --keep /tmp/walkthrough && cp /tmp/walkthrough/cscan.png docs/images/
set -euo pipefail

server="" readme="" budget=300 keep=""
while [ $# -gt 0 ]; do
  case "$1" in
    --server) server=$2; shift 2 ;;
    --readme) readme=$2; shift 2 ;;
    --timeout) budget=$2; shift 2 ;;
    --keep) keep=$2; shift 2 ;;
    *) echo "usage: $0 --server BINARY --readme README.md [--timeout SECONDS] [--keep DIR]" >&2
       exit 2 ;;
  esac
done
[ -x "$server" ] || { echo "walkthrough: no server binary '$server'" >&2; exit 2; }
[ -f "$readme" ] || { echo "walkthrough: no README '$readme'" >&2; exit 2; }
repo=$(cd "$(dirname "$readme")" && pwd)

tmp=$(mktemp -d "${TMPDIR:-/tmp}/utcell-walkthrough.XXXXXX")
pid=""
cleanup() {
  if [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null; then
    kill -TERM "$pid" 2>/dev/null || true
    for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$pid" 2>/dev/null || true
    wait "$pid" 2>/dev/null || true
  fi
  rm -rf "$tmp"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# The walkthrough's blocks: ```sh fences between "## Walkthrough..." and the next "## ".
awk '/^## /{inside = /^## Walkthrough/; next}
     inside && /^```sh[[:space:]]*$/ {code = 1; blocks++; next}
     code && /^```/ {code = 0; next}
     code {print}
     END {if (!blocks) exit 1}' "$readme" >"$tmp/walkthrough.sh" ||
  { echo "walkthrough: no \`\`\`sh block under '## Walkthrough' in $readme" >&2; exit 1; }
echo "walkthrough: $(grep -c . "$tmp/walkthrough.sh") lines of shell from $readme"

"$server" --bind 127.0.0.1 --port 0 --db "$tmp/utcell.db" >"$tmp/server.out" 2>"$tmp/server.err" &
pid=$!
U=""
for _ in $(seq 600); do  # 60 s: a server under AddressSanitizer starts slowly
  U=$(sed -n 's#^listening on \(http://127\.0\.0\.1:[0-9][0-9]*\)$#\1#p' "$tmp/server.out")
  [ -n "$U" ] && break
  kill -0 "$pid" 2>/dev/null || break
  sleep 0.1
done
if [ -z "$U" ]; then
  echo "walkthrough: the server did not print 'listening on http://127.0.0.1:PORT'" >&2
  cat "$tmp/server.out" "$tmp/server.err" >&2
  exit 1
fi
echo "walkthrough: server at $U"

cp -R "$repo/examples" "$tmp/work"
export U
# The README is for Debian: its python3 is /usr/bin/python3, with python3-h5py
# (scripts/install-deps.sh); a pyenv or venv python3 first on PATH has no h5py.
export PATH="/usr/bin:$PATH"
rc=0
(cd "$tmp/work" &&
  timeout --kill-after=10 "$budget" \
    bash -c 'set -euo pipefail; exec 3>"$1"; BASH_XTRACEFD=3; set -x; source "$2"' \
    walkthrough "$tmp/trace" "$tmp/walkthrough.sh") || rc=$?
if [ "$rc" -ne 0 ]; then
  [ "$rc" -eq 124 ] && echo "walkthrough: timed out after $budget s" >&2
  echo "walkthrough: failed with status $rc; the last commands run:" >&2
  tail -n 15 "$tmp/trace" >&2
  echo "walkthrough: the server's log (last 30 lines):" >&2
  tail -n 30 "$tmp/server.err" >&2
  exit 1
fi
echo "walkthrough: every command succeeded"
if [ -n "$keep" ]; then
  mkdir -p "$keep" && cp -R "$tmp/work/." "$keep/"
  echo "walkthrough: its files are in $keep"
fi

# SIGTERM stops the server gracefully: it exits 0 (under AddressSanitizer, also without
# a leak report).
kill -TERM "$pid"
for _ in $(seq 300); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
status=0
kill -0 "$pid" 2>/dev/null && { echo "walkthrough: the server did not stop within 30 s of SIGTERM" >&2; exit 1; }
wait "$pid" || status=$?
pid=""
if [ "$status" -ne 0 ]; then
  echo "walkthrough: the server exited with status $status after SIGTERM" >&2
  tail -n 30 "$tmp/server.err" >&2
  exit 1
fi
echo "walkthrough: the server stopped (exit 0)"
