"""The prompt files (`prompts/*.md`) and their `{{name}}` placeholders."""

from __future__ import annotations

import re
from functools import lru_cache
from pathlib import Path

from protoact.errors import ConfigurationError

PROMPT_DIR = Path(__file__).resolve().parent / "prompts"
_PLACEHOLDER = re.compile(r"\{\{(\w+)\}\}")


@lru_cache(maxsize=32)
def load_prompt(name: str) -> str:
    path = PROMPT_DIR / f"{name}.md"
    try:
        return path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigurationError(f"missing prompt file: {exc}", source=str(path)) from exc


def render(name: str, **values: str) -> str:
    """Fill a prompt's placeholders; every placeholder must be given (a typo must not reach the model)."""
    template = load_prompt(name)
    needed = set(_PLACEHOLDER.findall(template))
    missing = needed - values.keys()
    if missing:
        raise ConfigurationError(f"prompt {name!r} needs {', '.join(sorted(missing))}")
    return _PLACEHOLDER.sub(lambda m: values[m.group(1)], template)
