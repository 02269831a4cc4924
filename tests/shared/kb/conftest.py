"""Fixtures of the knowledge-base tests: a real Chroma store in tmp_path, real MiniLM embeddings."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("HF_HUB_OFFLINE", "1")

REPO = Path(__file__).resolve().parents[3]
EXAMPLES = REPO / "examples"


# A fixed corpus of three bundled examples, so that adding examples to the project does not change
# what these tests expect.
CORPUS = ("hek293-passage-trypsin", "hela-seeding-96-well", "pbmc-isolation-ficoll")


@pytest.fixture(scope="session")
def examples_dir(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("examples")
    for slug in CORPUS:
        assert (EXAMPLES / slug / "original_protocol.txt").is_file(), f"examples/{slug} is missing"
        (root / slug).symlink_to(EXAMPLES / slug, target_is_directory=True)
    return root


@pytest.fixture
def kb(tmp_path: Path):
    from protoact.kb import KnowledgeBase

    return KnowledgeBase(tmp_path / "kb")


@pytest.fixture(scope="session")
def plain_files(tmp_path_factory) -> Path:
    """Annotated plain-text examples without any centrifugation (for ranking and text ingest)."""
    root = tmp_path_factory.mktemp("plain")
    (root / "plate_reading.txt").write_text(
        "Original Procedure:\nPipette 20 μL of CCK-8 reagent into every well of a 96-well plate, wait, then read "
        "its absorbance at 450 nm in a microplate reader.\n\nParsing Result:\n\n"
        "Monitor Condition: CCK-8 reagent and the 96-well plate are at hand.\n"
        "Subtask 1: Pipette 20 μL of CCK-8 reagent into every well of the 96-well plate.\n"
        "Subtask 2: Read the plate's absorbance at 450 nm in a microplate reader.\n", encoding="utf-8")
    (root / "tissue_mincing.txt").write_text(
        "Original Procedure:\nMince the cartilage with sterile scissors into 1 mm³ pieces in a glass petri dish.\n\n"
        "Parsing Result:\n\nMonitor Condition: Cartilage in a glass petri dish and sterile scissors are available.\n"
        "Subtask 1: Cut the cartilage into pieces of about 1 mm³ with the sterile scissors.\n", encoding="utf-8")
    return root
