# The API and the worker share one image; docker-compose.yml picks the command.
FROM python:3.11-slim-bookworm
ENV PYTHONDONTWRITEBYTECODE=1 PYTHONUNBUFFERED=1 PIP_NO_CACHE_DIR=1 HF_HUB_OFFLINE=1 TRANSFORMERS_OFFLINE=1
WORKDIR /app
RUN apt-get update -qq && apt-get install -y -qq --no-install-recommends curl && rm -rf /var/lib/apt/lists/*
# torch first, CPU build (otherwise pip resolves a multi-GB CUDA build through transformers).
ARG TORCH_INDEX=https://download.pytorch.org/whl/cpu
RUN pip install --index-url "$TORCH_INDEX" torch==2.13.0
COPY pyproject.toml README.md alembic.ini ./
COPY shared ./shared
COPY services/api ./services/api
COPY services/worker ./services/worker
COPY schemas ./schemas
COPY migrations ./migrations
COPY examples ./examples
RUN pip install -e . && useradd --create-home --uid 10001 protoact && mkdir -p /data && chown protoact /data
USER protoact
ENV PROTOACT_KB_DIR=/data/kb PROTOACT_KB_UPLOADS_DIR=/data/kb_uploads
EXPOSE 8000
CMD ["python", "-m", "protoact_api.cli", "serve", "--host", "0.0.0.0", "--port", "8000", "--workers", "2"]
