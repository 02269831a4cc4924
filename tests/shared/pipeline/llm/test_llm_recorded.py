"""The openai backend's exact behaviour on recorded responses.

The replies below stand for what a paid OpenAI-compatible API (a strong model) answers; they are
served over real HTTP by a loopback `ScriptedProxy`, so the whole client path (LangChain, the
OpenAI SDK, retries, parsing) runs. Only the model is a double, hence the `test_recorded_` names.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from llm_test_servers import ScriptedProxy, completion, error, reply
from protoact.action_space import validate_program
from protoact.config import ProtoActSettings
from protoact.errors import BackendError, ConfigurationError, ValidationFailed
from protoact.ir import parse_ir, write_ir
from protoact.pipeline import (
    NoteOutcome,
    Reference,
    act_schema,
    parse_notes,
    proto_rag,
    refine_checker,
    run_pipeline,
)
from protoact.pipeline.llm import OpenAIBackend
from protoact.pipeline.llm.client import ChatClient
from protoact.pipeline.llm.judge import judge_parse
from typer.testing import CliRunner

Y0 = """Monitor Condition: A 15 mL centrifuge tube holding the cell suspension is available.
Subtask 1: Place the 15 mL centrifuge tube into a rotor position in the centrifuge.
Subtask 2: Set the centrifuge to 300 × g for 5 min using the centrifuge control panel.
Subtask 3: Start the centrifuge.

Monitor Condition: The centrifuge has completed the 5-min run.
Subtask 4: Remove the 15 mL centrifuge tube from the centrifuge."""

Y1 = Y0 + "\nSubtask 5: Use the pipette to aspirate the supernatant from the 15 mL centrifuge tube and dispense it into the waste container."

PROTOCOL = "Centrifuge the cell suspension in a 15 mL tube at 300 × g for 5 min, then discard the supernatant."
NOTES = "1. The supernatant must be removed after centrifugation.\n2. Use the 15 mL tube named in the protocol.\n3. Add a wash with PBS."

PROGRAM = {"stages": [
    {"monitor": [{"type": "resource_ready", "prepare": "15 mL centrifuge tube with cell suspension"}],
     "subtasks": [{"action": "put_into_centrifuge", "object": "15 mL centrifuge tube"},
                  {"action": "set_centrifuge", "force": "300g", "time": "5min"},
                  {"action": "start_device", "device": "centrifuge"}]},
    {"monitor": [{"type": "wait_time", "time": "5min", "device": "centrifuge"}],
     "subtasks": [{"action": "take_out_centrifuge", "object": "15 mL centrifuge tube"},
                  {"action": "discard_supernatant", "object": "15 mL centrifuge tube"}]}]}


def backend_for(proxy: ScriptedProxy, **kwargs) -> OpenAIBackend:
    client = ChatClient(base_url=proxy.base_url, model="recorded-model", api_key="test", max_retries=2,
                        timeout_s=30, retry_base_s=0.01)
    return OpenAIBackend(client, **{"repair_rounds": 2, **kwargs})


def last_user(request: dict) -> str:
    return [m for m in request["messages"] if m["role"] == "user"][-1]["content"]


def test_recorded_proto_rag_gives_exact_y0() -> None:
    refs = [Reference(id="abc-000", source="pbmc-isolation-ficoll", text="Monitor Condition: Example block.\nSubtask 1: x.")]
    with ScriptedProxy(script=[reply(completion("Here is the parse:\n\n" + Y0, prompt_tokens=900, completion_tokens=120))]) as proxy:
        result = proto_rag(PROTOCOL, backend=backend_for(proxy), retriever=None)
        assert write_ir(result.y0) == Y0
        assert result.info.prompt_tokens == 900 and result.info.completion_tokens == 120
        assert result.info.backend == "openai" and result.info.model == "recorded-model"
    with ScriptedProxy(script=[reply(completion(Y0))]) as proxy:
        y0, _, history = backend_for(proxy).parse(PROTOCOL, refs)
        sent = proxy.requests[0]
    assert write_ir(y0) == Y0
    system, user = sent["messages"][0]["content"], sent["messages"][1]["content"]
    assert "put_into_centrifuge(object)" in system  # the action space, injected from the schema file
    assert "Example 1 (pbmc-isolation-ficoll)" in user and PROTOCOL in user
    assert [m["role"] for m in history] == ["system", "user", "assistant"] and history[2]["content"] == Y0


def test_recorded_unreadable_parse_is_repaired_then_fails_clearly() -> None:
    with ScriptedProxy(script=[reply(completion("Sure, I can help with that protocol!")), reply(completion(Y0))]) as proxy:
        y0, info, _ = backend_for(proxy).parse(PROTOCOL, [])
        assert "no 'Monitor Condition:' block" in last_user(proxy.requests[1])
    assert write_ir(y0) == Y0 and info.extra["repair_rounds"] == 1 and info.extra["calls"] == 2
    with ScriptedProxy(default=reply(completion("I cannot do that."))) as proxy:
        with pytest.raises(BackendError, match="no readable Monitor Condition/Subtask parse in 3 tries"):
            backend_for(proxy).parse(PROTOCOL, [])
        assert len(proxy.requests) == 3


def test_recorded_refine_checker_returns_y1_and_note_accounts() -> None:
    account = [{"note": 1, "outcome": "applied", "subtasks": [5], "reason": "added the supernatant removal"},
               {"note": 2, "outcome": "already satisfied", "subtasks": [1, 4, 99], "reason": "the tube was named"}]
    answer = f"1. Revised parse:\n{Y1}\n\n```json\n{json.dumps(account)}\n```\n"
    y0 = parse_ir(Y0)
    history = [{"role": "system", "content": "sys"}, {"role": "user", "content": "parse this"},
               {"role": "assistant", "content": Y0}]
    with ScriptedProxy(script=[reply(completion(answer))]) as proxy:
        result = refine_checker(y0, NOTES, history, backend=backend_for(proxy), protocol=PROTOCOL)
        sent = proxy.requests[0]["messages"]
    assert write_ir(result.y1) == Y1
    assert sent[:3] == history  # the conversation is continued, not restarted
    assert "3. Add a wash with PBS." in sent[3]["content"]
    outcomes = {a.number: (a.outcome, a.subtasks) for a in result.notes}
    assert outcomes == {1: (NoteOutcome.APPLIED, [5]), 2: (NoteOutcome.ALREADY_SATISFIED, [1, 4]),
                        3: (NoteOutcome.NOT_APPLIED, [])}
    assert result.notes[2].reason == "the model gave no account of this note"
    assert result.history[-1]["role"] == "assistant" and result.history[-1]["content"].startswith(Y1)
    # a second round of notes continues the same conversation
    with ScriptedProxy(script=[reply(completion(Y1 + '\n\n[{"note": 1, "outcome": "already_satisfied"}]'))]) as proxy:
        second = refine_checker(result.y1, "1. Keep the tube.", result.history, backend=backend_for(proxy),
                                protocol=PROTOCOL)
        sent = proxy.requests[0]["messages"]
    assert sent[:len(result.history)] == result.history and len(sent) == len(result.history) + 1
    assert second.notes[0].outcome == NoteOutcome.ALREADY_SATISFIED


def test_recorded_refine_without_account_reports_not_applied() -> None:
    with ScriptedProxy(script=[reply(completion(Y1))]) as proxy:
        y1, accounts, info, _ = backend_for(proxy).refine(parse_ir(Y0), parse_notes(NOTES), [], PROTOCOL)
        sent = proxy.requests[0]["messages"]
    assert write_ir(y1) == Y1
    assert [a.outcome for a in accounts] == [NoteOutcome.NOT_APPLIED] * 3
    assert any("no JSON account" in w for w in info.warnings)
    assert sent[2] == {"role": "assistant", "content": Y0}  # a fresh conversation ending in Y0


def test_recorded_act_schema_repairs_violations() -> None:
    broken = json.loads(json.dumps(PROGRAM))
    broken["stages"][0]["subtasks"][1] = {"action": "set_centrifuge", "force": "300g", "speed": "1000rpm", "time": "5min"}
    broken["stages"][1]["subtasks"].append({"action": "wait", "time": "5min"})
    with ScriptedProxy(script=[reply(completion(json.dumps(broken))), reply(completion(json.dumps(PROGRAM)))]) as proxy:
        result = act_schema(parse_ir(Y1), backend=backend_for(proxy, structured_mode="json_object_schema"))
        first, second = proxy.requests
    assert result.program == PROGRAM and result.violations == [] and result.repair_rounds == 1
    assert first["response_format"]["type"] == "json_object" and "stages" in first["response_format"]["schema"]["properties"]
    feedback = last_user(second)
    assert "/stages/0/subtasks/1" in feedback and "unknown action 'wait'" in feedback
    assert result.info.extra["structured_mode"] == "json_object_schema" and result.info.extra["calls"] == 2


def test_recorded_act_schema_never_reports_an_invalid_program_as_success() -> None:
    bad = {"stages": [{"monitor": [{"type": "wait_time"}], "subtasks": [{"action": "spin"}]}]}
    with ScriptedProxy(default=reply(completion(json.dumps(bad)))) as proxy:
        with pytest.raises(ValidationFailed) as caught:
            act_schema(parse_ir(Y1), backend=backend_for(proxy, structured_mode="json_object_schema", repair_rounds=1))
        assert len(proxy.requests) == 2
    assert {v["pointer"] for v in caught.value.details} == {"/stages/0/monitor/0/time", "/stages/0/subtasks/0/action"}
    with ScriptedProxy(default=reply(completion("not json at all"))) as proxy, \
            pytest.raises(BackendError, match="no JSON action program in 2 tries"):
        backend_for(proxy, structured_mode="json_object", repair_rounds=1).to_program(parse_ir(Y1))
    with ScriptedProxy(default=reply(completion('{"stages": [', finish="length"))) as proxy, \
            pytest.raises(BackendError, match="cut off at the token limit"):
        backend_for(proxy, structured_mode="json_object", repair_rounds=0).to_program(parse_ir(Y1))


def test_recorded_tool_call_and_auto_fallback() -> None:
    with ScriptedProxy(script=[reply(completion(None, tool_args=PROGRAM))]) as proxy:
        program, info = backend_for(proxy, structured_mode="tool_call").to_program(parse_ir(Y1))
        sent = proxy.requests[0]
    assert program == PROGRAM
    assert sent["tool_choice"] == {"type": "function", "function": {"name": "action_program"}}
    assert sent["tools"][0]["function"]["parameters"]["required"] == ["stages"]
    # auto: a server that rejects json_schema (400) and json_object+schema (422) gets a tool call
    script = [error(400, "response_format json_schema unsupported"), error(422, "unknown field schema"),
              reply(completion(None, tool_args=PROGRAM)), reply(completion(None, tool_args=PROGRAM))]
    with ScriptedProxy(script=script) as proxy:
        backend = backend_for(proxy, structured_mode="auto")
        program, info = backend.to_program(parse_ir(Y1))
        again, info2 = backend.to_program(parse_ir(Y1))  # remembered: no more probing
        kinds = [r.get("response_format", {}).get("type") or ("tool" if "tools" in r else None) for r in proxy.requests]
    assert program == again == PROGRAM
    assert kinds == ["json_schema", "json_object", "tool", "tool"]
    assert info.extra["structured_mode"] == "tool_call" and "refused" in info.warnings[0]
    assert info2.warnings == []


def test_recorded_run_pipeline_with_the_knowledge_base(tmp_path: Path) -> None:
    from protoact.kb import KnowledgeBase

    kb = KnowledgeBase(tmp_path / "kb")
    examples = Path(__file__).resolve().parents[4] / "examples"
    # a fixed corpus, so that adding bundled examples does not change the expected ranking
    kb.add([examples / slug for slug in ("hek293-passage-trypsin", "hela-seeding-96-well", "pbmc-isolation-ficoll")])
    account = [{"note": n, "outcome": "applied", "subtasks": [5], "reason": "done"} for n in (1, 2, 3)]
    script = [reply(completion(Y0)), reply(completion(f"{Y1}\n\n{json.dumps(account)}")),
              reply(completion(json.dumps(PROGRAM)))]
    with ScriptedProxy(script=script) as proxy:
        result = run_pipeline(PROTOCOL, NOTES, backend=backend_for(proxy), retriever=kb, top_k=3)
        first_user = proxy.requests[0]["messages"][1]["content"]
    assert len(result.rag.references) == 3
    assert all(f"({r.source})" in first_user for r in result.rag.references)
    assert result.rag.references[0].source in {"pbmc-isolation-ficoll", "hek293-passage-trypsin"}
    assert write_ir(result.final_ir) == Y1 and result.schema.program == PROGRAM
    assert validate_program(result.schema.program) == []
    assert json.loads(json.dumps(result.to_dict()))["config"]["backend"] == "openai"


VERDICT = {"score": 3.5, "advantages": ["centrifugation written in full"], "main_problems": ["no supernatant removal"],
           "summary": "Mostly executable; one step is missing."}


def test_recorded_judge_validates_and_repairs_the_score() -> None:
    junk = {**VERDICT, "score": 7}
    with ScriptedProxy(script=[reply(completion("no idea")), reply(completion(json.dumps(junk))),
                               reply(completion(json.dumps(VERDICT)))]) as proxy:
        result = judge_parse(PROTOCOL, Y0, backend=backend_for(proxy, structured_mode="json_object"))
        feedback = last_user(proxy.requests[2])
    assert (result.score, result.advantages, result.main_problems, result.summary) == (
        3.5, VERDICT["advantages"], VERDICT["main_problems"], VERDICT["summary"])
    assert "one of 1, 1.5, 2, ..., 5, got 7" in feedback
    assert result.info.extra["repair_rounds"] == 2
    with ScriptedProxy(default=reply(completion(json.dumps({**VERDICT, "score": 2.25})))) as proxy, \
            pytest.raises(BackendError, match="no usable verdict in 3 tries"):
        judge_parse(PROTOCOL, Y0, backend=backend_for(proxy, structured_mode="json_object"))


def test_recorded_judge_caps_overlong_points_after_decoding() -> None:
    """The length caps live in code, not in the decoding schema (llama.cpp turns `maxLength` into
    a grammar nested once per character and refuses it past 256 levels)."""
    from protoact.pipeline.llm.judge import JUDGE_SCHEMA, MAX_POINT_CHARS, MAX_SUMMARY_CHARS

    assert "maxLength" not in json.dumps(JUDGE_SCHEMA)
    wordy = {**VERDICT, "advantages": ["x" * 1000] * 9, "summary": "y" * 1000}
    with ScriptedProxy(script=[reply(completion(json.dumps(wordy)))]) as proxy:
        result = judge_parse(PROTOCOL, Y0, backend=backend_for(proxy, structured_mode="json_object"))
    assert len(result.advantages) == 6 and all(len(a) == MAX_POINT_CHARS for a in result.advantages)
    assert len(result.summary) == MAX_SUMMARY_CHARS and result.summary.endswith("…")
    assert result.main_problems == VERDICT["main_problems"]


def test_recorded_judge_cli(monkeypatch, tmp_path: Path) -> None:
    import typer
    from protoact.cli.judge import judge_command

    app = typer.Typer()
    app.command()(judge_command)
    app.command("other")(lambda: None)  # keep judge a named sub-command, as the lead mounts it
    (tmp_path / "p.txt").write_text(PROTOCOL, encoding="utf-8")
    (tmp_path / "y.txt").write_text(Y0, encoding="utf-8")
    with ScriptedProxy(script=[reply(completion(json.dumps(VERDICT)))]) as proxy:
        monkeypatch.setenv("PROTOACT_LLM_BASE_URL", proxy.base_url)
        monkeypatch.setenv("PROTOACT_LLM_MODEL", "recorded-model")
        from protoact.config import get_settings

        get_settings.cache_clear()
        try:
            out = CliRunner().invoke(app, ["judge-command", str(tmp_path / "p.txt"), str(tmp_path / "y.txt")])
            missing = CliRunner().invoke(app, ["judge-command", str(tmp_path / "nope.txt"), str(tmp_path / "y.txt")])
        finally:
            get_settings.cache_clear()
    assert out.exit_code == 0, out.output
    assert json.loads(out.stdout) == VERDICT
    assert missing.exit_code != 0 and missing.stderr.startswith("error: ") and "nope.txt" in missing.stderr


def test_from_settings_needs_an_endpoint() -> None:
    with pytest.raises(ConfigurationError, match="PROTOACT_LLM_BASE_URL"):
        OpenAIBackend.from_settings(ProtoActSettings(llm_base_url=None, llm_model="m"))
    with pytest.raises(ConfigurationError, match="structured-output mode"):
        OpenAIBackend.from_settings(ProtoActSettings(llm_base_url="http://127.0.0.1:9/v1", llm_model="m"),
                                    structured_mode="grammar")
