from __future__ import annotations

from typing import Any

from pydantic import BaseModel, Field, model_validator

from protoact_api.body import Body


class ExampleUpload(Body):
    """An annotated example: a protocol and its Monitor/Subtask annotation (BioP2E form), or one
    annotated text ("Original Procedure: ... Parsing Result: ...")."""

    title: str = Field(min_length=1, max_length=200, pattern=r"^[A-Za-z0-9][A-Za-z0-9._ -]*$")
    protocol_text: str | None = Field(default=None, max_length=2_000_000)
    annotation: str | None = Field(default=None, max_length=2_000_000, description="Monitor Condition/Subtask text")
    text: str | None = Field(default=None, max_length=2_000_000)

    @model_validator(mode="after")
    def _shape(self) -> ExampleUpload:
        pair = self.protocol_text is not None and self.annotation is not None
        alone = self.text is not None and self.protocol_text is None and self.annotation is None
        if pair == alone or (pair and self.text is not None):
            raise ValueError("give `protocol_text` and `annotation`, or `text` alone")
        return self


class SearchHit(BaseModel):
    id: str
    source: str
    text: str
    distance: float | None
    metadata: dict[str, Any]
