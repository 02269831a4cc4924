"""The renderer (rendering.py): complete actions written as subtask sentences the mapper reads back."""

import subprocess
import sys

import pytest
from protoact.ir import parse_ir
from protoact.pipeline.rules.mapper import ir_to_program
from protoact.pipeline.rules.rendering import render

ACTIONS = [
    {"action": "aspirate", "amount": "3mL", "object": "MEM"},
    {"action": "dispense", "place": "T25 flask", "amount": "3mL"},
    {"action": "put_into_centrifuge", "object": "15 mL centrifuge tube"},
    {"action": "set_centrifuge", "force": "300g", "time": "4min"},
    {"action": "start_device", "device": "centrifuge"},
    {"action": "take_out_centrifuge", "object": "15 mL centrifuge tube"},
    {"action": "discard_supernatant", "object": "15 mL centrifuge tube"},
    {"action": "resuspension", "object": "15 mL centrifuge tube"},
    {"action": "transfer", "object": "T25 flask", "source": "workspace", "target": "microscopic observation area"},
    {"action": "microscopic_observe", "object": "T25 flask"},
]


def _mapped(sentences: list[str]) -> list[dict]:
    ir = "Monitor Condition: The required reagents and tools are available.\n" + "\n".join(
        f"Subtask {k}: {sentence}" for k, sentence in enumerate(sentences, 1))
    program, _, _ = ir_to_program(parse_ir(ir))
    return [a for st in program["stages"] for a in st["subtasks"]]


def test_rendered_sentences_map_back_to_the_same_actions():
    out = render(ACTIONS)
    assert out[0][1] == ACTIONS[:2]  # an aspirate with its dispense is one subtask
    assert [acts for _sentence, acts in out[1:]] == [[a] for a in ACTIONS[2:]]
    assert _mapped([sentence for sentence, _acts in out]) == ACTIONS


def test_rinsing_a_strainer_is_an_aspirate_line_and_a_rinse_line():
    rinse = [{"action": "aspirate", "amount": "2mL", "object": "PBS"},
             {"action": "dispense", "place": "the inner surface of the 70 μm cell strainer", "amount": "2mL"}]
    out = render(rinse)
    assert [acts for _sentence, acts in out] == [[rinse[0]], [rinse[1]]]
    back = _mapped([sentence for sentence, _acts in out])
    assert [a["action"] for a in back] == ["aspirate", "dispense"]
    assert back[0] == rinse[0]
    assert back[1]["place"].startswith("the inner surface of") and back[1]["place"].endswith("cell strainer")
    assert back[1]["amount"] == "2mL"


def test_an_action_without_a_sentence_form_is_refused():
    with pytest.raises(ValueError, match="no sentence form"):
        render([{"action": "levitate", "object": "T25 flask"}])


def test_the_rules_package_renders_without_the_refiner():
    code = ("import sys, protoact.pipeline.rules.rendering, protoact.pipeline.rules.faithful; "
            "print(sorted(m for m in sys.modules if m.startswith('protoact.refine')))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"
