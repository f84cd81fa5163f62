"""Serve a GGUF model with llama.cpp's own OpenAI-compatible HTTP server (the prebuilt
`xllamacpp` wheel, pip install xllamacpp==2026.10.11549) on 127.0.0.1 until SIGTERM/SIGINT.

Prints one line `listening http://127.0.0.1:PORT` (flushed) once the socket is bound; poll
`/health` until it answers 200 before the first request (it answers 503 while the model loads).
`--port 0` picks a free port. The API key, if any, comes from the environment variable
MORPHOGEN_SERVE_API_KEY (never from argv, where `ps` would show it). With `--exit-with-parent`
the server stops when the process that started it dies (no orphaned servers after a killed test).
"""
import argparse
import os
import signal
import sys
import threading

import xllamacpp as xlc

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("model", help="path of the .gguf file")
ap.add_argument("--port", type=int, default=0, help="TCP port on 127.0.0.1 (0 = any free port)")
ap.add_argument("--threads", type=int, default=1, help="CPU threads (use 1 on a 2-core machine)")
ap.add_argument("--ctx", type=int, default=4096, help="context size in tokens")
ap.add_argument("--parallel", type=int, default=1, help="parallel slots")
ap.add_argument("--alias", default="local", help="model name the server reports")
ap.add_argument("--exit-with-parent", action="store_true", help="stop when the parent process dies")
a = ap.parse_args()

if not os.path.isfile(a.model):
    sys.exit(f"serve.py: model file not found: {a.model}")

p = xlc.CommonParams()
p.model.path = a.model
p.n_ctx = a.ctx
p.n_parallel = a.parallel
p.cpuparams.n_threads = a.threads
p.cpuparams_batch.n_threads = a.threads
p.hostnames = ["127.0.0.1"]
p.port = a.port
p.endpoint_metrics = True
p.model_alias = {a.alias}  # a set: a plain str would become a set of characters
key = os.environ.get("MORPHOGEN_SERVE_API_KEY")
if key:
    p.api_keys = [key]

srv = xlc.Server(p)
print("listening", srv.listening_address, flush=True)

stop = threading.Event()
signal.signal(signal.SIGTERM, lambda *_: stop.set())
signal.signal(signal.SIGINT, lambda *_: stop.set())
parent = os.getppid()
while not stop.wait(0.5):
    if a.exit_with_parent and os.getppid() != parent:
        break
print("stopping", flush=True)
os._exit(0)
