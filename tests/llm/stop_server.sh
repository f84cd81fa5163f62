#!/usr/bin/env bash
# Stop the server started by tests/llm/start_server.sh (by its recorded pid only).
set -euo pipefail
venv="${MORPHOGEN_VENV:-./.venv-ci}"
state="${MORPHOGEN_LLM_STATE:-$venv/llm-server}"
[ -s "$state/pid" ] || { echo "stop_server.sh: no server recorded in $state" >&2; exit 0; }
pid="$(cat "$state/pid")"
if kill -0 "$pid" 2>/dev/null; then
  kill "$pid"
  for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
  kill -0 "$pid" 2>/dev/null && kill -9 "$pid"
fi
rm -f "$state/pid" "$state/url"
