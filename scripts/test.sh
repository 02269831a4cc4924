#!/usr/bin/env bash
# Set up everything the test suite needs on a fresh machine, then run the whole suite:
#   1. the main environment (.venv) and the system services the service tests start themselves
#      (PostgreSQL 15 and Redis binaries; the tests run private instances on free loopback ports);
#   2. the main suite (domain library, API, worker) with pytest;
#   3. the sim_runner suite in its own environment (.venv-sim: LeRobot 0.4.4, MuJoCo).
# Exit status is non-zero if any part fails. Extra arguments go to the main pytest run.
set -uo pipefail
cd "$(dirname "$0")/.."
export PROTOACT_DATA_ROOT=${PROTOACT_DATA_ROOT:-$(cd .. && pwd)/shared}
export HF_HUB_OFFLINE=1 TRANSFORMERS_OFFLINE=1 TOKENIZERS_PARALLELISM=false ANONYMIZED_TELEMETRY=False
status=0

PROTOACT_EXTRAS=dev,llm-server bash scripts/setup.sh || exit 1
if [[ -x scripts/setup_services.sh ]]; then bash scripts/setup_services.sh || exit 1; fi

echo "== main suite ==" >&2
.venv/bin/python -m pytest --ignore=tests/services/sim_runner "$@"
rc=$?
# pytest exit 5 means no tests were collected: that is a failure of this script, not a pass.
[[ $rc -ne 0 ]] && status=1

if [[ -x services/sim_runner/scripts/setup_env.sh && -d tests/services/sim_runner ]]; then
  echo "== sim_runner suite ==" >&2
  if bash services/sim_runner/scripts/setup_env.sh; then
    MUJOCO_GL=${MUJOCO_GL:-egl} .venv-sim/bin/python -m pytest --confcutdir=tests/services/sim_runner tests/services/sim_runner
    [[ $? -ne 0 ]] && status=1
  else
    echo "sim_runner environment setup failed" >&2
    status=1
  fi
fi
exit $status
