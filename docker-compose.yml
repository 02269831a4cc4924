# The same services as scripts/stack.sh, for real deployments: only the settings differ
# (PostgreSQL instead of SQLite, a redis service instead of a local redis-server).
#   docker compose up -d --scale worker=4
# Secrets: set PROTOACT_BOOTSTRAP_ADMIN_KEY, PROTOACT_CALLBACK_SECRET and POSTGRES_PASSWORD in .env.
x-app-env: &app-env
  PROTOACT_DATABASE_URL: postgresql+psycopg://protoact:${POSTGRES_PASSWORD:-protoact}@postgres:5432/protoact
  PROTOACT_BROKER_URL: redis://redis:6379/0
  PROTOACT_SIM_RUNNER_URL: http://sim_runner:8200
  PROTOACT_CALLBACK_SECRET: ${PROTOACT_CALLBACK_SECRET:-change-me}
  PROTOACT_BOOTSTRAP_ADMIN_KEY: ${PROTOACT_BOOTSTRAP_ADMIN_KEY:-}
  PROTOACT_KB_DIR: /data/kb
  PROTOACT_LLM_BASE_URL: ${PROTOACT_LLM_BASE_URL:-}
  PROTOACT_LLM_MODEL: ${PROTOACT_LLM_MODEL:-}
  PROTOACT_LLM_API_KEY: ${PROTOACT_LLM_API_KEY:-}

services:
  postgres:
    image: postgres:15
    environment:
      POSTGRES_USER: protoact
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:-protoact}
      POSTGRES_DB: protoact
    volumes: [pgdata:/var/lib/postgresql/data]
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U protoact -d protoact"]
      interval: 5s
      timeout: 3s
      retries: 20

  redis:
    image: redis:7
    command: ["redis-server", "--appendonly", "yes"]
    volumes: [redisdata:/data]
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      timeout: 3s
      retries: 20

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
    depends_on:
      migrate: {condition: service_completed_successfully}
      redis: {condition: service_healthy}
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
    depends_on:
      migrate: {condition: service_completed_successfully}
      redis: {condition: service_healthy}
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
