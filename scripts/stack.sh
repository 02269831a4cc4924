#!/usr/bin/env bash
# Start the ProtoAct stack on embedded defaults and keep it serving until interrupted:
#   - a Redis broker with AOF persistence (redis-server, installed by scripts/setup_services.sh if missing),
#   - SQLite (migrated with Alembic) under $PROTOACT_STACK_DIR,
#   - a Chroma server (`chroma run`) holding the knowledge base, shared by the API and the worker,
#   - a Celery worker (with the beat scheduler for the sweep),
#   - the API on http://127.0.0.1:8000 (OpenAPI docs at /docs).
# Each service is supervised: one that exits is started again (the others keep serving).
# Secrets: outside development mode (PROTOACT_DEV_MODE=1, which scripts/run.sh sets) the API and the
# worker refuse to start without PROTOACT_CALLBACK_SECRET (whsec_<base64>).
# Then it sends a bundled example protocol (examples/<slug>/original_protocol.txt) through the API
# and prints the resulting program. The same services run under docker-compose.yml for deployments;
# only settings (PROTOACT_* variables) differ.
#
# Settings: PROTOACT_API_PORT (8000), PROTOACT_STACK_DIR (~/.protoact/stack), STACK_EXAMPLE (a slug),
# STACK_SEED_KB (1: add the other examples to the knowledge base first), STACK_DEMO (1: run the demo).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
PY="${PYTHON:-$ROOT/.venv/bin/python}"
[ -x "$PY" ] || PY="$(command -v python3)"
STATE="${PROTOACT_STACK_DIR:-$HOME/.protoact/stack}"
API_PORT="${PROTOACT_API_PORT:-8000}"
mkdir -p "$STATE"

if ! command -v redis-server >/dev/null 2>&1; then
  echo "stack: no redis-server here; installing it (scripts/setup_services.sh redis)"
  bash "$ROOT/scripts/setup_services.sh" redis
fi

free_port() { "$PY" -c 'import socket,sys
p=int(sys.argv[1]); s=socket.socket()
try: s.bind(("127.0.0.1",p))
except OSError: s=socket.socket(); s.bind(("127.0.0.1",0))
print(s.getsockname()[1]); s.close()' "$1"; }

if [ "${PROTOACT_DEV_MODE:-0}" != "1" ] && [ -z "${PROTOACT_CALLBACK_SECRET:-}" ]; then
  echo "stack: set PROTOACT_CALLBACK_SECRET (whsec_<base64 of 32 random bytes>), or PROTOACT_DEV_MODE=1 on a" \
       "development machine (scripts/run.sh does)" >&2
  exit 2
fi

REDIS_PORT="$(free_port "${STACK_REDIS_PORT:-6379}")"
CHROMA_PORT="$(free_port "${STACK_CHROMA_PORT:-8001}")"
if ! "$PY" -c "import socket; s=socket.socket(); s.bind(('127.0.0.1', $API_PORT))" 2>/dev/null; then
  echo "stack: port $API_PORT is taken; set PROTOACT_API_PORT" >&2; exit 1
fi

export PROTOACT_DATABASE_URL="${PROTOACT_DATABASE_URL:-sqlite:///$STATE/protoact.db}"
export PROTOACT_BROKER_URL="${PROTOACT_BROKER_URL:-redis://127.0.0.1:$REDIS_PORT/0}"
export PROTOACT_KB_DIR="${PROTOACT_KB_DIR:-$STATE/kb}"
export PROTOACT_KB_URL="${PROTOACT_KB_URL:-http://127.0.0.1:$CHROMA_PORT}"
export PROTOACT_KB_UPLOADS_DIR="${PROTOACT_KB_UPLOADS_DIR:-$STATE/kb_uploads}"
export PROTOACT_API_PORT="$API_PORT"
export PYTHONPATH="$ROOT${PYTHONPATH:+:$PYTHONPATH}"

PIDS=()
cleanup() {
  trap - INT TERM EXIT
  echo; echo "stack: stopping"
  for pid in "${PIDS[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for pid in "${PIDS[@]}"; do wait "$pid" 2>/dev/null || true; done
}
trap 'cleanup; exit 130' INT TERM
trap cleanup EXIT

# supervise NAME LOG CMD...: run CMD, and run it again whenever it exits, until the stack stops.
supervise() {
  local name="$1" log="$2"; shift 2
  (
    child=""
    trap '[ -n "$child" ] && kill -TERM "$child" 2>/dev/null; wait "$child" 2>/dev/null; exit 0' TERM INT
    while true; do
      "$@" >>"$log" 2>&1 &
      child=$!
      wait "$child" && rc=0 || rc=$?
      echo "stack: $name exited (status $rc); starting it again in 1 s (log $log)" >&2
      sleep 1
    done
  ) &
  PIDS+=($!)
}

supervise redis "$STATE/redis.log" redis-server --port "$REDIS_PORT" --bind 127.0.0.1 --save "" \
  --appendonly yes --appendfsync everysec --dir "$STATE"
echo "stack: redis on 127.0.0.1:$REDIS_PORT with AOF persistence (log $STATE/redis.log)"

supervise chroma "$STATE/chroma.log" env ANONYMIZED_TELEMETRY=False "$(dirname "$PY")/chroma" run \
  --path "$PROTOACT_KB_DIR" --host 127.0.0.1 --port "$CHROMA_PORT"
echo "stack: chroma server on $PROTOACT_KB_URL (data $PROTOACT_KB_DIR, log $STATE/chroma.log)"

"$PY" -m protoact_api.cli migrate
echo "stack: database $PROTOACT_DATABASE_URL migrated"

supervise worker "$STATE/worker.log" "$PY" -m celery -A protoact_worker.celery_app:app worker -B \
  --schedule "$STATE/beat-schedule" -c "${PROTOACT_WORKER_CONCURRENCY:-2}" -Q protoact,protoact.maintenance -l info
echo "stack: celery worker started (log $STATE/worker.log)"

supervise api "$STATE/api.log" "$PY" -m protoact_api.cli serve --host 127.0.0.1 --port "$API_PORT"

"$PY" - "$API_PORT" <<'PYEOF'
import sys, time, httpx
url = f"http://127.0.0.1:{sys.argv[1]}/readyz"
deadline = time.monotonic() + 90
while time.monotonic() < deadline:
    try:
        if httpx.get(url, timeout=5).status_code == 200:
            sys.exit(0)
    except httpx.HTTPError:
        pass
    time.sleep(0.3)
print(f"stack: the API did not become ready at {url}", file=sys.stderr)
sys.exit(1)
PYEOF
echo "stack: API ready on http://127.0.0.1:$API_PORT (docs: http://127.0.0.1:$API_PORT/docs)"

if [ "${STACK_DEMO:-1}" = "1" ]; then
  KEY="$("$PY" -m protoact_api.cli create-api-key --name "stack-demo-$(date +%s)" --scopes admin,lims,reviewer \
         | "$PY" -c 'import json,sys; print(json.load(sys.stdin)["key"])')"
  echo "stack: demo API key (admin, lims, reviewer): $KEY"
  "$PY" - "$API_PORT" "$KEY" "$ROOT/examples" "${STACK_EXAMPLE:-}" "${STACK_SEED_KB:-1}" <<'PYEOF'
import json, sys, time
from pathlib import Path
import httpx

port, key, examples, wanted, seed = sys.argv[1], sys.argv[2], Path(sys.argv[3]), sys.argv[4], sys.argv[5] == "1"
api = httpx.Client(base_url=f"http://127.0.0.1:{port}", headers={"Authorization": f"Bearer {key}"}, timeout=120)
folders = sorted(p for p in examples.glob("*") if (p / "original_protocol.txt").is_file())
if not folders:
    sys.exit(f"stack: no example protocols under {examples}")
chosen = next((p for p in folders if p.name == wanted), folders[0])
if seed:
    for f in folders:
        if f == chosen or not (f / "monitor_subtask_annotation.txt").is_file():
            continue
        r = api.post("/v1/kb/examples", json={"title": f.name, "protocol_text": (f / "original_protocol.txt").read_text(),
                                              "annotation": (f / "monitor_subtask_annotation.txt").read_text()})
        print(f"stack: knowledge base <- {f.name}: HTTP {r.status_code}")
text = (chosen / "original_protocol.txt").read_text(encoding="utf-8")
p = api.post("/v1/protocols", json={"external_id": f"example:{chosen.name}", "title": chosen.name, "text": text,
                                    "metadata": {"source": "examples/"}})
p.raise_for_status()
protocol = p.json()
r = api.post(f"/v1/protocols/{protocol['id']}/parses", json={"backend": "rules"})
r.raise_for_status()
location = r.headers["Location"]
print(f"stack: POST /v1/protocols -> {protocol['id']}; parse queued at {location}")
deadline = time.monotonic() + 300
while time.monotonic() < deadline:
    parse = api.get(location).json()
    if parse["status"] in ("succeeded", "failed"):
        break
    time.sleep(0.3)
if parse["status"] != "succeeded":
    sys.exit(f"stack: parse {parse['id']} {parse['status']}: {json.dumps(parse.get('error'))}")
program = api.get(f"{location}/program")
print(f"stack: parse {parse['id']} succeeded (backend {parse['backend']}, timings {parse['timings']})")
print(f"stack: GET {location}/program (ETag {program.headers.get('etag')}):")
print(json.dumps(program.json(), indent=2, ensure_ascii=False))
PYEOF
fi

echo "stack: reviewer pages on http://127.0.0.1:$API_PORT/ui (sign in with an API key of reviewer or admin scope${KEY:+, e.g. the demo key above})"
echo "stack: serving on http://127.0.0.1:$API_PORT; Ctrl-C to stop"
wait
