"""The one settings object of a sim_runner process (environment variables PROTOACT_SIM_*)."""

from __future__ import annotations

from functools import lru_cache

from pydantic_settings import BaseSettings, SettingsConfigDict


class SimSettings(BaseSettings):
    model_config = SettingsConfigDict(env_prefix="PROTOACT_SIM_", extra="ignore")

    device: str = "auto"          # auto -> cuda when present, else cpu
    image_size: int = 96          # square camera images (front and wrist)
    chunk_size: int = 10          # scripted policy chunk length
    http_timeout_s: float = 30.0  # client -> policy server
    max_workers: int = 1          # runner job service: evaluations run one at a time
    max_body_bytes: int = 8 << 20  # policy server / job service: larger request bodies get 413
    max_sessions: int = 64        # policy server: per-client policy states kept (LRU)
    policy_allow: str = ""        # job service: policy servers it may reach (see outbound.py); empty = default policy

    def resolve_device(self) -> str:
        if self.device != "auto":
            return self.device
        try:
            import torch

            return "cuda" if torch.cuda.is_available() else "cpu"
        except Exception:
            return "cpu"


@lru_cache
def get_settings() -> SimSettings:
    return SimSettings()
