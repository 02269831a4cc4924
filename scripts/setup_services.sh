#!/usr/bin/env bash
# Idempotently install the server binaries the service tests and `scripts/stack.sh` need:
# redis-server and the PostgreSQL 15 server (Debian puts them under /usr/lib/postgresql/15/bin).
# Nothing is started here: the pytest fixtures (tests/services/conftest.py) and stack.sh start
# private instances on free loopback ports.
set -euo pipefail

need=()
command -v redis-server >/dev/null 2>&1 || need+=(redis-server)
[ -x /usr/lib/postgresql/15/bin/postgres ] && [ -x /usr/lib/postgresql/15/bin/initdb ] || need+=(postgresql-15)

if [ ${#need[@]} -eq 0 ]; then
  echo "setup_services: redis-server and postgresql-15 already installed"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
echo "setup_services: installing ${need[*]}"
$SUDO apt-get update -qq
# --no-install-recommends keeps it small; policy-rc.d stops Debian from auto-starting the
# system-wide instances (we run private ones).
if [ ! -e /usr/sbin/policy-rc.d ]; then
  printf '#!/bin/sh\nexit 101\n' | $SUDO tee /usr/sbin/policy-rc.d >/dev/null
  $SUDO chmod +x /usr/sbin/policy-rc.d
  trap '$SUDO rm -f /usr/sbin/policy-rc.d' EXIT
fi
$SUDO apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
command -v redis-server >/dev/null
[ -x /usr/lib/postgresql/15/bin/postgres ]
id postgres >/dev/null 2>&1 || { echo "setup_services: no postgres user after install" >&2; exit 1; }
echo "setup_services: done"
