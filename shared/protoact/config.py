"""Settings of the domain library (one pydantic-settings object per process).

Services extend `ProtoActSettings` with their own fields; everything reads `PROTOACT_*` variables.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from pydantic import AliasChoices, Field
from pydantic_settings import BaseSettings, SettingsConfigDict

PACKAGE_DIR = Path(__file__).resolve().parent
# In a source checkout (editable install, containers that copy the repo) the project root is two
# levels above the package: shared/protoact -> repo root.
PROJECT_ROOT = PACKAGE_DIR.parent.parent


class ProtoActSettings(BaseSettings):
    model_config = SettingsConfigDict(env_prefix="PROTOACT_", env_file=".env", extra="ignore", populate_by_name=True)

    schemas_dir: Path = Field(default=PROJECT_ROOT / "schemas", description="Folder holding action_space.yaml")
    data_root: Path = Field(default=PROJECT_ROOT.parent / "shared", description="The team's read-only data folder")
    examples_dir: Path = Field(default=PROJECT_ROOT / "examples")
    scibert_model_path: Path | None = Field(default=None, description="Local SciBERT model folder for SciBERTScore")
    tagger_model_dir: Path | None = Field(default=None, description="Entity tagger model folder (default: the shipped one)")

    # Knowledge base / retrieval
    kb_dir: Path = Field(default=Path.home() / ".protoact" / "kb")
    kb_url: str | None = Field(default=None, description="A Chroma server (`chroma run`) shared by several processes; "
                                                         "unset: open kb_dir in this process")
    kb_collection: str = "protoact_examples"
    kb_chunk_size: int = 1200
    kb_chunk_overlap: int = 150
    retrieval_top_k: int = 5

    # LLM backend (any OpenAI-compatible endpoint)
    # The usual OpenAI variables are honoured too, so existing client setups work unchanged.
    llm_base_url: str | None = Field(default=None, validation_alias=AliasChoices("PROTOACT_LLM_BASE_URL", "OPENAI_BASE_URL"))
    llm_model: str | None = Field(default=None, validation_alias=AliasChoices("PROTOACT_LLM_MODEL", "OPENAI_MODEL"))
    llm_api_key: str | None = Field(default=None, validation_alias=AliasChoices("PROTOACT_LLM_API_KEY", "OPENAI_API_KEY"))
    llm_timeout_s: float = 120.0
    llm_max_retries: int = 4
    llm_repair_rounds: int = 2
    llm_temperature: float = 0.0
    llm_structured_output: str = Field(
        default="auto", description="auto | json_schema | json_object_schema | tool_call | json_object")
    llm_max_tokens: int | None = None
    # hybrid backend: also send the protocol sentences the rules parser leaves out to the LLM
    hybrid_llm_sentences: bool = False

    @property
    def action_space_path(self) -> Path:
        return self.schemas_dir / "action_space.yaml"

    @property
    def biop2e_dir(self) -> Path:
        return self.data_root / "biop2e"


@lru_cache(maxsize=1)
def get_settings() -> ProtoActSettings:
    return ProtoActSettings()
