#!/usr/bin/env bash
# The main job on embedded defaults, on a fresh machine: set up, then start the ProtoAct stack
# (API on http://127.0.0.1:8000 with docs at /docs, a Celery worker, SQLite, a Chroma server with
# the bundled examples, and a Redis broker this script provides), send a bundled example protocol
# through the REST API, print the resulting program, and keep serving until interrupted (Ctrl-C).
# It runs in DEVELOPMENT MODE: built-in secrets, outbound URLs limited to loopback. A deployment
# sets real secrets instead (see docker-compose.yml). See scripts/stack.sh for its settings.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export HF_HUB_OFFLINE=1 TRANSFORMERS_OFFLINE=1 ANONYMIZED_TELEMETRY=False
export PROTOACT_DEV_MODE=1
echo "run: DEVELOPMENT MODE (PROTOACT_DEV_MODE=1): built-in callback secret, outbound URLs to loopback only," \
     "/metrics open. Not for a deployment." >&2
exec bash scripts/stack.sh "$@"
