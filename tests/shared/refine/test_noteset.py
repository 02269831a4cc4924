"""Every note of the reviewer-note test set gets its true outcome and the revision expected."""

from __future__ import annotations

from pathlib import Path

import pytest
from protoact.config import get_settings
from protoact.refine.noteset import load_cases, run_case

SET = Path(__file__).with_name("reviewer_notes.yaml")
REPO = Path(__file__).resolve().parents[3]
CASES = load_cases(SET)


def test_the_set_has_enough_notes_of_every_kind():
    outcomes = {c["outcome"] for c in CASES}
    assert len(CASES) >= 30
    assert outcomes == {"applied", "partially_applied", "already_satisfied", "not_applied"}
    assert sum(1 for c in CASES if "wlp" in c) >= 5 and sum(1 for c in CASES if "protocol" in c) >= 5


@pytest.mark.parametrize("case", CASES, ids=[c["id"] for c in CASES])
def test_reviewer_note(case, backend):
    result = run_case(case, backend, REPO, get_settings().data_root)
    if result is None:
        pytest.skip(f"WLP data not found under {get_settings().data_root}/wlp (set PROTOACT_DATA_ROOT)")
    assert result.outcome_right, f"outcome {result.account.outcome}, expected {case['outcome']}: {result.account.reason}"
    assert not result.problems, result.problems
