"""The hybrid backend: rules first; only the notes the rules cannot read go to the LLM, whose edits
are validated, applied and checked like every other note.

`test_recorded_*` serve replies standing for a strong paid model over real loopback HTTP
(`ScriptedProxy`); the `llm_server` test runs the real local llama.cpp server with SmolLM2, whose
edits are usually invalid: they must then be rejected with a reason, never reported applied.
"""

from __future__ import annotations

import dataclasses
import json

import pytest
from llm_test_servers import ScriptedProxy, completion, forward, reply
from protoact.action_space import load_action_space
from protoact.ir import write_ir
from protoact.pipeline import NoteOutcome, parse_notes, run_pipeline
from protoact.pipeline.hybrid import HybridBackend
from protoact.pipeline.llm import OpenAIBackend
from protoact.pipeline.llm.client import ChatClient

# A protocol written for these tests.
PROTOCOL = """1. Take the culture dish out of the incubator and remove the spent medium.
2. Add 2 mL of PBS, swirl the dish and remove the PBS.
3. Add 1 mL of trypsin and incubate at 37 °C for 3 min.
4. Collect the cells into a 15 mL centrifuge tube and centrifuge at 200 × g for 5 min.
5. Discard the supernatant, then resuspend the cells in 4 mL of DMEM with 10% FBS."""

READABLE = "After the supernatant is discarded, gently shake the 15 mL centrifuge tube."
UNREADABLE = "Have a look at the pellet before the DMEM goes in."


def hybrid_for(url: str, **kwargs) -> HybridBackend:
    client = ChatClient(base_url=url, model="recorded-model", api_key="test", max_retries=0, timeout_s=600,
                        retry_base_s=0.01)
    return HybridBackend(OpenAIBackend(client, **{"repair_rounds": 1, **kwargs}))


def _numbered(backend: HybridBackend) -> list[tuple[str, int]]:
    y0, _, _ = backend.parse(PROTOCOL, [])
    return [(s.text, s.number) for _, s in y0.iter_subtasks()]


def _edits(*notes: dict) -> dict:
    return completion(json.dumps({"notes": list(notes)}), prompt_tokens=900, completion_tokens=60)


def test_recorded_no_call_when_the_rules_read_every_note():
    with ScriptedProxy(script=[]) as proxy:
        backend = hybrid_for(proxy.base_url)
        result = run_pipeline(PROTOCOL, f"1. {READABLE}", backend=backend)
        assert proxy.requests == []
    assert result.refine.notes[0].outcome == NoteOutcome.APPLIED
    assert result.refine.info.extra["calls"] == 0 and result.refine.info.prompt_tokens == 0


def test_recorded_only_the_unreadable_note_goes_to_the_llm_and_its_edit_is_checked():
    probe = hybrid_for("http://127.0.0.1:9/v1")
    numbers = _numbered(probe)
    add_dmem = next(n for t, n in numbers if "aspirate 4 mL of DMEM" in t)
    answer = _edits({"note": 2, "edits": [{"kind": "add", "before": add_dmem, "actions": [
        {"action": "transfer", "object": "15 mL centrifuge tube", "source": "workspace", "target": "microscopic observation area"},
        {"action": "microscopic_observe", "object": "15 mL centrifuge tube"}]}]})
    with ScriptedProxy(script=[reply(answer)]) as proxy:
        backend = hybrid_for(proxy.base_url)
        result = run_pipeline(PROTOCOL, f"1. {READABLE}\n2. {UNREADABLE}", backend=backend)
        assert len(proxy.requests) == 1
        sent = proxy.requests[0]["messages"][-1]["content"]
    assert UNREADABLE in sent and READABLE not in sent
    by = {a.number: a for a in result.refine.notes}
    assert by[1].outcome == NoteOutcome.APPLIED and not by[1].reason.startswith("read by the LLM")
    assert by[2].outcome == NoteOutcome.APPLIED and by[2].reason.startswith("read by the LLM")
    info = result.refine.info
    assert info.extra["calls"] == 1 and info.prompt_tokens == 900 and info.extra["llm_notes"] == [2]
    texts = [s.text for _, s in result.refine.y1.iter_subtasks()]
    k = next(i for i, t in enumerate(texts) if "aspirate 4 mL of DMEM" in t)
    assert texts[k - 1] == "Observe the cells in the 15 mL centrifuge tube under a microscope."
    assert "Gently shake the 15 mL centrifuge tube." in texts[k - 4:k]


def test_recorded_invalid_edits_are_rejected_with_the_reason_not_applied():
    answer = _edits({"note": 1, "edits": [{"kind": "add", "after": 99, "actions": [{"action": "shake", "object": "dish"}]},
                                          {"kind": "add", "after": 2, "actions": [{"action": "flick", "object": "pellet"}]},
                                          {"kind": "set", "subtask": 2, "action": "aspirate", "key": "colour", "value": "red"}]})
    with ScriptedProxy(script=[reply(answer)]) as proxy:
        backend = hybrid_for(proxy.base_url)
        y0, _, history = backend.parse(PROTOCOL, [])
        y1, accounts, _, _ = backend.refine(y0, parse_notes(f"1. {UNREADABLE}"), history, PROTOCOL)
    a = accounts[0]
    assert a.outcome == NoteOutcome.NOT_APPLIED
    assert "99" in a.reason and "flick" in a.reason and "colour" in a.reason
    assert write_ir(y1) == write_ir(y0)


def test_recorded_an_edit_that_does_not_hold_is_not_reported_applied():
    """The model removes a subtask the protocol asks for: the engine refuses (it contradicts the protocol)."""
    numbers = _numbered(hybrid_for("http://127.0.0.1:9/v1"))
    swirl = next(n for t, n in numbers if t.startswith("Gently shake"))  # the swirl of step 2
    answer = _edits({"note": 1, "edits": [{"kind": "remove", "subtask": swirl}]})
    with ScriptedProxy(script=[reply(answer)]) as proxy:
        backend = hybrid_for(proxy.base_url)
        y0, _, history = backend.parse(PROTOCOL, [])
        y1, accounts, _, _ = backend.refine(y0, parse_notes(f"1. Subtask {swirl} is bogus."), history, PROTOCOL)
    assert accounts[0].outcome == NoteOutcome.NOT_APPLIED
    assert "contradicts the protocol" in accounts[0].reason
    assert write_ir(y1) == write_ir(y0)


def test_recorded_malformed_answer_is_repaired_once_then_the_rules_outcome_stands():
    with ScriptedProxy(script=[reply(completion("I would add a flick.")), reply(completion("{\"edits\": []}"))]) as proxy:
        backend = hybrid_for(proxy.base_url)
        y0, _, history = backend.parse(PROTOCOL, [])
        y1, accounts, info, _ = backend.refine(y0, parse_notes(f"1. {UNREADABLE}"), history, PROTOCOL)
        assert len(proxy.requests) == 2
        assert "could not be used" in proxy.requests[1]["messages"][-1]["content"]
    assert accounts[0].outcome == NoteOutcome.NOT_APPLIED
    assert any("no usable edits" in w for w in info.warnings)
    assert write_ir(y1) == write_ir(y0)


SHORT = "1. Centrifuge the cells in a 15 mL tube at 300 × g for 5 min, then discard the supernatant."


@pytest.mark.llm_server
def test_local_model_edits_are_checked_or_rejected(llm_server: str):
    """SmolLM2 under the edit schema (a short protocol and a slice of the action space keep the prompt
    small enough for a CPU): whatever it proposes goes through validation and the checks."""
    full = load_action_space()
    space = dataclasses.replace(full, actions={k: full.actions[k] for k in ("shake", "resuspension", "discard_supernatant")})
    with ScriptedProxy(upstream=llm_server, default=forward()) as proxy:
        client = ChatClient(base_url=proxy.base_url, model="smollm2", api_key="local", max_retries=0, timeout_s=600)
        backend = HybridBackend(OpenAIBackend(client, space=space, structured_mode="json_object_schema", repair_rounds=0,
                                              max_tokens=80))
        y0, _, history = backend.parse(SHORT, [])
        y1, accounts, info, _ = backend.refine(y0, parse_notes("1. Have a look at the pellet afterwards."), history, SHORT)
        assert len(proxy.requests) == 1
    a = accounts[0]
    assert info.extra["calls"] == 1 and (info.prompt_tokens or 0) > 0
    if a.outcome == NoteOutcome.APPLIED:
        assert a.edits and a.evidence  # it can only be applied when its check holds on Y1
    else:
        assert a.reason
        if a.outcome == NoteOutcome.NOT_APPLIED:
            assert write_ir(y1) == write_ir(y0)
