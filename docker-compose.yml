# The same services as scripts/stack.sh, for real deployments: only the settings differ
# (PostgreSQL instead of SQLite, a redis service instead of a local redis-server, Chroma's official
# server image for the knowledge base that every API and worker container shares).
#   docker compose up -d --scale worker=4
# Secrets are required (compose refuses to start without them, and so do the API and the worker):
# set POSTGRES_PASSWORD, PROTOACT_CALLBACK_SECRET (whsec_<base64 of 32 random bytes>) and
# PROTOACT_BOOTSTRAP_ADMIN_KEY in .env; optionally PROTOACT_METRICS_TOKEN for /metrics and
# PROTOACT_OUTBOUND_ALLOW (JSON list) if callbacks must reach private addresses.
x-app-env: &app-env
  PROTOACT_DATABASE_URL: postgresql+psycopg://protoact:${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD in .env}@postgres:5432/protoact
  PROTOACT_BROKER_URL: redis://redis:6379/0
  PROTOACT_SIM_RUNNER_URL: http://sim_runner:8200
  PROTOACT_CALLBACK_SECRET: ${PROTOACT_CALLBACK_SECRET:?set PROTOACT_CALLBACK_SECRET (whsec_...) in .env}
  PROTOACT_BOOTSTRAP_ADMIN_KEY: ${PROTOACT_BOOTSTRAP_ADMIN_KEY:-}
  PROTOACT_METRICS_TOKEN: ${PROTOACT_METRICS_TOKEN:-}
  PROTOACT_OUTBOUND_ALLOW: ${PROTOACT_OUTBOUND_ALLOW:-[]}
  PROTOACT_KB_URL: http://chroma:8000
  PROTOACT_KB_DIR: /data/kb
  PROTOACT_LLM_BASE_URL: ${PROTOACT_LLM_BASE_URL:-}
  PROTOACT_LLM_MODEL: ${PROTOACT_LLM_MODEL:-}
  PROTOACT_LLM_API_KEY: ${PROTOACT_LLM_API_KEY:-}

services:
  postgres:
    image: postgres:15
    environment:
      POSTGRES_USER: protoact
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD in .env}
      POSTGRES_DB: protoact
    volumes: [pgdata:/var/lib/postgresql/data]
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U protoact -d protoact"]
      interval: 5s
      timeout: 3s
      retries: 20

  redis:
    image: redis:7
    # AOF, fsync every second: queued tasks survive a Redis restart (at most ~1 s lost; the sweep
    # re-sends what the SQL rows say is still to do).
    command: ["redis-server", "--appendonly", "yes", "--appendfsync", "everysec"]
    volumes: [redisdata:/data]
    restart: unless-stopped
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      timeout: 3s
      retries: 20

  # The knowledge base: one Chroma server for every API and worker container (several processes
  # opening one Chroma folder read stale indexes).
  chroma:
    image: chromadb/chroma:1.5.9
    environment:
      ANONYMIZED_TELEMETRY: "False"
    volumes: [chromadata:/data]
    restart: unless-stopped
    healthcheck:
      test: ["CMD-SHELL", "bash -c 'exec 3<>/dev/tcp/127.0.0.1/8000' || exit 1"]
      interval: 10s
      timeout: 3s
      retries: 12

  migrate:
    build: {context: ., dockerfile: docker/app.Dockerfile}
    image: protoact-app
    environment: *app-env
    command: ["python", "-m", "protoact_api.cli", "migrate"]
    depends_on:
      postgres: {condition: service_healthy}
    restart: "no"

  api:
    image: protoact-app
    environment: *app-env
    ports: ["8000:8000"]
    volumes: [kbdata:/data]
    restart: unless-stopped
    depends_on:
      migrate: {condition: service_completed_successfully}
      redis: {condition: service_healthy}
      chroma: {condition: service_healthy}
    healthcheck:
      test: ["CMD", "curl", "-fsS", "http://127.0.0.1:8000/readyz"]
      interval: 10s
      timeout: 5s
      retries: 12

  worker:
    image: protoact-app
    environment: *app-env
    volumes: [kbdata:/data]
    command: ["celery", "-A", "protoact_worker.celery_app:app", "worker", "-Q", "protoact,protoact.maintenance",
              "-c", "2", "-l", "info"]
    restart: unless-stopped
    depends_on:
      migrate: {condition: service_completed_successfully}
      redis: {condition: service_healthy}
      chroma: {condition: service_healthy}
    healthcheck:
      test: ["CMD-SHELL", "celery -A protoact_worker.celery_app:app inspect ping -d celery@$$HOSTNAME --timeout 5"]
      interval: 30s
      timeout: 15s
      retries: 5

  # Exactly one beat (the periodic sweep); workers scale freely.
  beat:
    image: protoact-app
    environment: *app-env
    command: ["celery", "-A", "protoact_worker.celery_app:app", "beat", "-l", "info",
              "--schedule", "/tmp/celerybeat-schedule"]
    restart: unless-stopped
    depends_on:
      redis: {condition: service_healthy}
    healthcheck:
      test: ["CMD-SHELL", "python -c \"import os, redis; redis.Redis.from_url(os.environ['PROTOACT_BROKER_URL']).ping()\""]
      interval: 30s
      timeout: 5s
      retries: 5

  sim_runner:
    build: {context: ., dockerfile: docker/sim_runner.Dockerfile}
    environment:
      MUJOCO_GL: egl
    healthcheck:
      test: ["CMD", "curl", "-fsS", "http://127.0.0.1:8200/healthz"]
      interval: 10s
      timeout: 5s
      retries: 12

volumes:
  pgdata: {}
  redisdata: {}
  kbdata: {}
  chromadata: {}
