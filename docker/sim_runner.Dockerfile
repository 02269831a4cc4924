# sim_runner: MuJoCo scene + evaluation job service (own environment, see services/sim_runner/README.md).
FROM python:3.11-slim-bookworm
ENV PYTHONDONTWRITEBYTECODE=1 PYTHONUNBUFFERED=1 PIP_NO_CACHE_DIR=1 HF_HUB_OFFLINE=1 MUJOCO_GL=egl
WORKDIR /app
RUN apt-get update -qq && apt-get install -y -qq --no-install-recommends curl libegl1 libgl1 libglib2.0-0 \
    && rm -rf /var/lib/apt/lists/*
ARG TORCH_INDEX=https://download.pytorch.org/whl/cpu
RUN pip install --index-url "$TORCH_INDEX" torch==2.14.1 torchvision==0.29.1
COPY services/sim_runner ./services/sim_runner
RUN pip install -r services/sim_runner/requirements-lerobot.txt && pip install --no-deps lerobot==0.4.4 \
    && pip install -e services/sim_runner && useradd --create-home --uid 10001 sim
USER sim
ENV PROTOACT_SIM_JOBS_DIR=/home/sim/jobs
EXPOSE 8200
CMD ["python", "-m", "protoact_sim.cli", "runner", "--host", "0.0.0.0", "--port", "8200"]
