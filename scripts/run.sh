#!/usr/bin/env bash
# The main job on embedded defaults, on a fresh machine: set up, then parse a bundled example
# protocol (with its reviewer notes) into Y0, Y1 and a validated action program, and score it
# against the example's own annotation.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export HF_HUB_OFFLINE=1 TRANSFORMERS_OFFLINE=1 ANONYMIZED_TELEMETRY=False
example=${1:-$(ls -d examples/*/ | head -1)}
example=${example%/}
mkdir -p out
echo "== parsing $example/original_protocol.txt ==" >&2
.venv/bin/protoact parse "$example/original_protocol.txt" --notes "$example/protocol_specific_notes.txt" \
  --format both --out "out/$(basename "$example").txt"
cat "out/$(basename "$example").txt"
