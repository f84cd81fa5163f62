#!/usr/bin/env bash
# Start llama.cpp's OpenAI-compatible server (xllamacpp) in the background on 127.0.0.1 at a
# free port, wait until /health answers 200, and print its base URL (http://127.0.0.1:PORT/v1).
#   usage: tests/llm/start_server.sh MODEL.gguf [ALIAS]      (ALIAS default: local)
# Needs `tests/llm/setup.sh` first. Uses 1 thread (2-core machines). State goes to
# $MORPHOGEN_LLM_STATE (default $MORPHOGEN_VENV/llm-server): pid, url, server.log.
# Stop it with tests/llm/stop_server.sh. Set MORPHOGEN_SERVE_API_KEY to require a key.
set -euo pipefail

here="$(cd "$(dirname "$0")" && pwd)"
model="${1:?usage: start_server.sh MODEL.gguf [ALIAS]}"
alias="${2:-local}"
venv="${MORPHOGEN_VENV:-./.venv-ci}"
py="${MORPHOGEN_PYTHON:-$venv/bin/python}"
state="${MORPHOGEN_LLM_STATE:-$venv/llm-server}"
mkdir -p "$state"

if [ -s "$state/pid" ] && kill -0 "$(cat "$state/pid")" 2>/dev/null; then
  echo "start_server.sh: a server is already running (pid $(cat "$state/pid"), $(cat "$state/url"))" >&2
  exit 1
fi
rm -f "$state/pid" "$state/url"

nohup "$py" "$here/serve.py" "$model" --port 0 --threads 1 --alias "$alias" \
  >"$state/stdout.log" 2>"$state/server.log" </dev/null &
echo $! >"$state/pid"

"$py" - "$state" <<'PY'
import sys, time, urllib.request, os
state = sys.argv[1]
pid = int(open(f"{state}/pid").read())
deadline = time.time() + 120
root = None
while time.time() < deadline:
    try:
        os.kill(pid, 0)
    except OSError:
        sys.exit("start_server.sh: the server exited; see " + state + "/server.log")
    if root is None:
        for line in open(f"{state}/stdout.log"):
            if line.startswith("listening "):
                root = line.split()[1]
    if root is not None:
        try:
            with urllib.request.urlopen(root + "/health", timeout=5) as r:
                if r.status == 200:
                    open(f"{state}/url", "w").write(root + "/v1\n")
                    print(root + "/v1")
                    sys.exit(0)
        except Exception:
            pass
    time.sleep(0.2)
sys.exit("start_server.sh: not healthy after 120 s; see " + state + "/server.log")
PY
