#!/usr/bin/env bash
# Idempotently install the server binaries the service tests and `scripts/stack.sh` need:
# redis-server and the PostgreSQL 15 server (Debian puts them under /usr/lib/postgresql/15/bin),
# and Debian's chromium for the browser tests of the reviewer pages (driven by Playwright's Python
# package through executable_path; `playwright install` is never run).
# Nothing is started here: the pytest fixtures (tests/services/conftest.py) and stack.sh start
# private instances on free loopback ports.
set -euo pipefail

# Usage: scripts/setup_services.sh [redis] [postgres] [chromium]   (default: all three)
want=("$@"); [ ${#want[@]} -eq 0 ] && want=(redis postgres chromium)
need=()
for w in "${want[@]}"; do
  case "$w" in
    redis) command -v redis-server >/dev/null 2>&1 || need+=(redis-server) ;;
    postgres) { [ -x /usr/lib/postgresql/15/bin/postgres ] && [ -x /usr/lib/postgresql/15/bin/initdb ]; } \
                || need+=(postgresql-15) ;;
    chromium) [ -x /usr/bin/chromium ] || need+=(chromium) ;;
    *) echo "setup_services: unknown component $w (redis|postgres|chromium)" >&2; exit 2 ;;
  esac
done

if [ ${#need[@]} -eq 0 ]; then
  echo "setup_services: ${want[*]} already installed"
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
for pkg in "${need[@]}"; do
  case "$pkg" in
    redis-server) command -v redis-server >/dev/null ;;
    chromium) [ -x /usr/bin/chromium ] ;;
    postgresql-15) [ -x /usr/lib/postgresql/15/bin/postgres ]
                   id postgres >/dev/null 2>&1 || { echo "setup_services: no postgres user after install" >&2; exit 1; } ;;
  esac
done
echo "setup_services: done"
