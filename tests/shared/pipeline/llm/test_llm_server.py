"""The openai backend against a real OpenAI-compatible server: llama-cpp-python running SmolLM2-135M
on loopback (started by the `llm_server` fixture; skipped with the reason when not installed).

What a 135M model writes is not meaningful, so these tests check what the server and the client
must guarantee: the HTTP round trip and token counts, schema-constrained output in both
llama.cpp forms, the auto fallback, bounded repair rounds that feed violations back, and the retry
policy (through a loopback proxy that fails first, then forwards to the real server).
"""

from __future__ import annotations

import dataclasses
import time

import jsonschema
import pytest
from llm_test_servers import ScriptedProxy, error, forward, free_port, stall
from protoact.action_space import load_action_space
from protoact.errors import BackendError, TransientBackendError, ValidationFailed
from protoact.ir import parse_ir
from protoact.pipeline import act_schema
from protoact.pipeline.llm import OpenAIBackend
from protoact.pipeline.llm.client import ChatClient
from protoact.pipeline.llm.judge import SCORES, judge_parse
from protoact.pipeline.llm.structured import decoding_schema

pytestmark = pytest.mark.llm_server

Y1 = parse_ir("Monitor Condition: The centrifuge has completed the 5-min run.\n"
              "Subtask 1: Remove the centrifuge tube from the centrifuge.\n"
              "Subtask 2: Use the pipette to aspirate the supernatant from the centrifuge tube and dispense it "
              "into the waste container.\n")


@pytest.fixture(scope="module")
def small_space():
    """A slice of the real action space: keeps prompt and grammar small enough for a CPU test."""
    full = load_action_space()
    return dataclasses.replace(
        full, monitors={k: full.monitors[k] for k in ("wait_time", "visual_state")},
        actions={k: full.actions[k] for k in ("take_out_centrifuge", "discard_supernatant", "repeat")})


def client_for(url: str, **kwargs) -> ChatClient:
    return ChatClient(base_url=url, model="smollm2", api_key="local",
                      **{"max_retries": 0, "timeout_s": 600, "retry_base_s": 0.05, **kwargs})


def test_chat_round_trip_reports_tokens(llm_server: str) -> None:
    reply = client_for(llm_server).chat([{"role": "user", "content": "Reply with the single word OK."}], max_tokens=8)
    assert isinstance(reply.content, str) and reply.content.strip()
    assert reply.prompt_tokens and reply.prompt_tokens > 5
    assert 1 <= reply.completion_tokens <= 8
    assert reply.attempts == 1


@pytest.mark.parametrize("mode", ["json_object_schema", "tool_call"])
def test_schema_constrained_program(llm_server: str, small_space, mode: str) -> None:
    with ScriptedProxy(upstream=llm_server) as proxy:
        backend = OpenAIBackend(client_for(proxy.base_url), space=small_space, structured_mode=mode,
                                repair_rounds=0, max_tokens=200)
        program, info = backend.to_program(Y1)
        sent = proxy.requests[0]
    jsonschema.validate(program, decoding_schema(small_space))  # the server honoured the schema
    if mode == "tool_call":
        assert sent["tool_choice"]["function"]["name"] == "action_program"
    else:
        assert sent["response_format"]["type"] == "json_object" and "schema" in sent["response_format"]
    assert info.extra["structured_mode"] == mode and info.model == "smollm2"
    assert info.prompt_tokens > 100 and info.completion_tokens > 5


def test_auto_mode_falls_back_when_json_schema_is_refused(llm_server: str, small_space) -> None:
    with ScriptedProxy(upstream=llm_server) as proxy:
        backend = OpenAIBackend(client_for(proxy.base_url, max_retries=3), space=small_space,
                                structured_mode="auto", repair_rounds=0, max_tokens=200)
        program, info = backend.to_program(Y1)
        forms = [r.get("response_format", {}).get("type") for r in proxy.requests]
    # llama-cpp-python answers the json_schema form with a 500 validation error: not retried
    assert forms == ["json_schema", "json_object"]
    assert info.extra["structured_mode"] == "json_object_schema"
    assert "refused" in info.warnings[0]
    jsonschema.validate(program, decoding_schema(small_space))


def test_repair_rounds_feed_violations_back_and_are_bounded(llm_server: str) -> None:
    """Plain JSON mode (no schema constraint): the tiny model's program breaks the action space, so
    every round sends the violations back, and the stage ends in a clear error."""
    with ScriptedProxy(upstream=llm_server) as proxy:
        backend = OpenAIBackend(client_for(proxy.base_url), structured_mode="json_object", repair_rounds=1,
                                max_tokens=120)
        with pytest.raises((ValidationFailed, BackendError)):
            act_schema(Y1, backend=backend)
        assert len(proxy.requests) == 2
        feedback = proxy.requests[1]["messages"][-1]["content"]
    assert feedback.startswith("That program breaks the action space:")
    assert "\n- " in feedback


def test_judge_score_is_on_the_scale(llm_server: str) -> None:
    backend = OpenAIBackend(client_for(llm_server), structured_mode="json_object_schema", repair_rounds=1,
                            max_tokens=300)
    result = judge_parse("Centrifuge at 300 g for 5 min, then discard the supernatant.",
                         "Monitor Condition: The centrifuge has completed the 5-min run.\n"
                         "Subtask 1: Remove the centrifuge tube from the centrifuge.", backend=backend)
    assert result.score in SCORES
    assert isinstance(result.summary, str) and result.summary
    assert result.info.extra["structured_mode"] == "json_object_schema"


def test_retries_429_and_500_then_succeeds(llm_server: str) -> None:
    script = [error(429, "slow down", retry_after="0"), error(503, "overloaded"), forward()]
    with ScriptedProxy(upstream=llm_server, script=script) as proxy:
        started = time.monotonic()
        reply = client_for(proxy.base_url, max_retries=3).chat([{"role": "user", "content": "Say OK."}], max_tokens=4)
        assert len(proxy.requests) == 3
    assert reply.attempts == 3 and reply.content.strip()
    assert time.monotonic() - started >= 0.05 + 0.1  # backed off between tries


def test_transient_failures_end_in_a_clear_error(llm_server: str) -> None:
    with ScriptedProxy(upstream=llm_server, default=error(500, "boom")) as proxy:
        with pytest.raises(TransientBackendError, match="still failing after 3 attempt"):
            client_for(proxy.base_url, max_retries=2).chat([{"role": "user", "content": "hi"}], max_tokens=2)
        assert len(proxy.requests) == 3
    with ScriptedProxy(upstream=llm_server, script=[stall(3.0), stall(3.0)]) as proxy:
        with pytest.raises(TransientBackendError, match="Timeout"):
            client_for(proxy.base_url, max_retries=1, timeout_s=0.5).chat([{"role": "user", "content": "hi"}], max_tokens=2)
        assert len(proxy.requests) == 2
    with pytest.raises(TransientBackendError, match="Connection"):
        client_for(f"http://127.0.0.1:{free_port()}/v1", max_retries=1).chat([{"role": "user", "content": "hi"}])


def test_refusals_are_not_retried(llm_server: str) -> None:
    with ScriptedProxy(upstream=llm_server, script=[error(401, "bad key")]) as proxy:
        with pytest.raises(BackendError, match=r"refused the request \(401\)") as caught:
            client_for(proxy.base_url, max_retries=3).chat([{"role": "user", "content": "hi"}])
        assert len(proxy.requests) == 1
    assert not isinstance(caught.value, TransientBackendError)
