#!/usr/bin/env bash
# Set up the main Python environment (.venv) for the domain library, the API and the worker.
# Idempotent: re-running only installs what changed. torch is installed FIRST from the CPU wheel,
# otherwise a dependency's plain "torch" requirement would pull a multi-GB CUDA build.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3.11}
VENV=${PROTOACT_VENV:-.venv}
EXTRAS=${PROTOACT_EXTRAS:-dev}

if [[ ! -x "$VENV/bin/python" ]]; then
  echo "setup: creating $VENV with $($PY --version)" >&2
  "$PY" -m venv "$VENV"
  "$VENV/bin/pip" install -q --upgrade pip
fi
if ! "$VENV/bin/python" -c 'import torch, sys; sys.exit(0 if torch.__version__.startswith("2.13.0") else 1)' 2>/dev/null; then
  echo "setup: installing torch 2.13.0 (CPU)" >&2
  "$VENV/bin/pip" install -q "torch==2.13.0"
fi
# llama-cpp-python (extra "llm-server", for the tests against a real local OpenAI-compatible server)
# compiles llama.cpp. Its default build targets the build machine's newest instructions
# (AVX-512/AMX), which crashes on the first generation on some of our VMs: build a portable one,
# without the wheel cache (a cached native build would be reused silently).
if [[ ",$EXTRAS," == *",llm-server,"* ]] && ! "$VENV/bin/python" -c 'import llama_cpp' 2>/dev/null; then
  echo "setup: building llama-cpp-python (portable CPU build, takes a few minutes)" >&2
  CMAKE_ARGS="-DGGML_NATIVE=OFF -DGGML_AVX512=OFF -DGGML_AMX_TILE=OFF -DGGML_AMX_INT8=OFF -DGGML_AMX_BF16=OFF -DGGML_AVX_VNNI=OFF" \
    "$VENV/bin/pip" install -q --no-cache-dir "llama-cpp-python[server]>=0.3,<0.4"
fi
stamp="$VENV/.protoact-installed"
want="$(sha256sum pyproject.toml | cut -c1-16)-$EXTRAS"
if [[ ! -f "$stamp" || "$(cat "$stamp")" != "$want" ]]; then
  echo "setup: installing protoact[$EXTRAS] (editable)" >&2
  "$VENV/bin/pip" install -q -e ".[$EXTRAS]"
  echo "$want" > "$stamp"
fi
echo "setup: main environment ready ($VENV)" >&2
