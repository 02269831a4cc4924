import copy
import json

import jsonschema
import pytest
from protoact.action_space import load_action_space, load_program_lenient, validate_program
from protoact.action_space.json_schema import action_program_json_schema, render_json_schema
from protoact.action_space.models import ActionProgram
from protoact.action_space.spec import parse_action_space
from protoact.config import get_settings
from protoact.errors import InputError, ValidationFailed

VALID = {
    "stages": [
        {
            "monitor": [{"type": "resource_ready", "prepare": "PBS, centrifuge tube"}],
            "subtasks": [
                {"action": "aspirate", "object": "PBS", "amount": "5mL"},
                {"action": "dispense", "place": "centrifuge tube", "amount": "5mL"},
                {"action": "shake", "object": "centrifuge tube"},
                {"action": "repeat", "back": "aspirate", "count": "2"},
                {"action": "set_centrifuge", "force": "300g", "time": "5min"},
                {"action": "set_device", "device": "water bath", "temp": "37℃", "time": "10min"},
            ],
        },
        {"monitor": [{"type": "wait_time", "time": "5min", "device": "centrifuge"}],
         "subtasks": [{"action": "take_out_centrifuge", "object": "centrifuge tube"}]},
    ]
}


def codes(program):
    return sorted((v.pointer, v.code) for v in validate_program(program))


def test_action_space_has_the_paper_inventory():
    space = load_action_space()
    assert len(space.actions) == 30
    assert set(space.monitors) == {"device_state", "wait_time", "visual_state", "resource_ready"}
    assert space.actions["set_centrifuge"].constraints[0].fields == ("force", "speed")
    assert space.actions["repeat"].parameters["count"].kind == "count"


def test_valid_program_has_no_violations():
    assert validate_program(VALID) == []
    assert ActionProgram.model_validate(VALID).to_dict()["stages"][0]["subtasks"][0]["amount"] == "5mL"


def test_every_problem_is_reported_at_once_with_pointers():
    bad = copy.deepcopy(VALID)
    subtasks = bad["stages"][0]["subtasks"]
    subtasks[0]["colour"] = "red"  # unknown parameter
    del subtasks[1]["amount"]  # missing parameter
    subtasks[4]["speed"] = "1000r/min"  # force AND speed
    subtasks[3]["count"] = "two"  # bad value kind
    subtasks.append({"action": "levitate", "object": "tube"})  # unknown action
    bad["stages"][1]["monitor"].append({"type": "vibes"})  # unknown monitor
    bad["stages"][0]["subtasks"][2]["object"] = 3  # not a string
    assert codes(bad) == [
        ("/stages/0/subtasks/0/colour", "unknown_parameter"),
        ("/stages/0/subtasks/1/amount", "missing_parameter"),
        ("/stages/0/subtasks/2/object", "bad_value"),
        ("/stages/0/subtasks/3/count", "bad_value"),
        ("/stages/0/subtasks/4", "constraint"),
        ("/stages/0/subtasks/6/action", "unknown_action"),
        ("/stages/1/monitor/1/type", "unknown_monitor"),
    ]
    with pytest.raises(ValidationFailed) as info:
        ActionProgram.model_validate(bad)
    assert len(info.value.details) == 7


@pytest.mark.parametrize(("kind_value", "ok"), [("2mL", True), ("500μL", True), ("V mL", True), ("appropriate volume", True),
                                               ("2 kg", False), ("12", False)])
def test_volume_kind(kind_value, ok):
    program = {"stages": [{"monitor": [], "subtasks": [{"action": "aspirate", "object": "PBS", "amount": kind_value}]}]}
    assert (validate_program(program) == []) is ok


def test_set_centrifuge_needs_exactly_one_of_force_and_speed():
    def prog(**params):
        return {"stages": [{"monitor": [], "subtasks": [{"action": "set_centrifuge", "time": "5min", **params}]}]}

    assert validate_program(prog(force="300g")) == []
    assert validate_program(prog(speed="1000r/min")) == []
    assert [v.code for v in validate_program(prog())] == ["constraint"]
    assert [v.code for v in validate_program(prog(force="300g", speed="1000r/min"))] == ["constraint"]


def test_set_device_takes_device_specific_keys_but_not_params():
    ok = {"stages": [{"monitor": [], "subtasks": [{"action": "set_device", "device": "shaker", "speed": "120r/min", "time": "1h"}]}]}
    assert validate_program(ok) == []
    bad = {"stages": [{"monitor": [], "subtasks": [{"action": "set_device", "device": "shaker", "params": "x", "temp": "hot"}]}]}
    assert codes(bad) == [("/stages/0/subtasks/0/params", "forbidden_parameter"), ("/stages/0/subtasks/0/temp", "bad_value")]


def test_repeat_count_accepts_int_or_digit_string_and_back_must_be_earlier():
    def prog(count, back="aspirate"):
        return {"stages": [{"monitor": [], "subtasks": [
            {"action": "aspirate", "object": "PBS", "amount": "2mL"}, {"action": "repeat", "back": back, "count": count}]}]}

    assert validate_program(prog(2)) == []
    assert validate_program(prog("2")) == []
    assert [v.code for v in validate_program(prog(0))] == ["bad_value"]
    assert [v.code for v in validate_program(prog("2", back="shake"))] == ["bad_reference"]


def test_lenient_loader_reports_quirks_without_changing_values():
    raw = {"stages": [{"monitor": [{"type": "visual_state", "time": "x"}],
                       "subtasks": [{"action": " discard_supernatant ", "object": "tube"},
                                    {"action": "repeat", "back": "discard_supernatant", "count": 1},
                                    "junk"]}]}
    loaded = load_program_lenient(raw)
    assert loaded.program["stages"][0]["subtasks"][0]["action"] == "discard_supernatant"
    assert loaded.program["stages"][0]["subtasks"][1]["count"] == 1
    assert loaded.program["stages"][0]["monitor"][0] == {"type": "visual_state", "time": "x"}
    got = {(q.pointer, q.code) for q in loaded.quirks}
    assert ("/stages/0/subtasks/0/action", "padded_name") in got
    assert ("/stages/0/subtasks/1/count", "int_count") in got
    assert ("/stages/0/subtasks/2", "not_an_object") in got
    assert ("/stages/0/monitor/0/time", "unknown_parameter") in got
    assert ("/stages/0/monitor/0/observe", "missing_parameter") in got
    with pytest.raises(InputError):
        load_program_lenient({"steps": []})


def test_ground_truth_files_load_and_quirks_are_the_documented_ones(biop2e_dirs):
    seen_codes = set()
    for folder in biop2e_dirs:
        loaded = load_program_lenient(json.loads((folder / "action_function_annotation.json").read_text()))
        seen_codes |= {q.code for q in loaded.quirks}
        # after the lenient pass only the documented schema drift remains
        remaining = {v.code for v in validate_program(loaded.program)}
        assert remaining <= {"unknown_parameter", "missing_parameter", "bad_reference"}, (folder.name, remaining)
    assert {"padded_name", "int_count", "unknown_parameter", "missing_parameter"} <= seen_codes


def test_exported_json_schema_is_in_sync_with_the_action_space():
    path = get_settings().schemas_dir / "action_program.schema.json"
    assert path.read_text(encoding="utf-8") == render_json_schema(), "run `protoact schema --write`"


def test_json_schema_agrees_with_the_validator():
    validator = jsonschema.Draft202012Validator(action_program_json_schema())
    assert list(validator.iter_errors(VALID)) == []
    for mutate in (
        lambda p: p["stages"][0]["subtasks"][0].update(colour="red"),
        lambda p: p["stages"][0]["subtasks"][1].pop("amount"),
        lambda p: p["stages"][0]["subtasks"][4].update(speed="1000r/min"),
        lambda p: p["stages"][0]["subtasks"][4].pop("force"),
        lambda p: p["stages"][0]["subtasks"].append({"action": "levitate"}),
        lambda p: p["stages"][0]["subtasks"][5].update(params="x"),
        lambda p: p["stages"][0]["subtasks"][0].update(amount="2 kg"),
    ):
        program = copy.deepcopy(VALID)
        mutate(program)
        assert validate_program(program), mutate
        assert list(validator.iter_errors(program)), mutate


def test_a_new_primitive_is_added_by_editing_the_data_only(tmp_path):
    import yaml

    raw = yaml.safe_load(get_settings().action_space_path.read_text(encoding="utf-8"))
    raw["actions"]["vortex"] = {"category": "general", "description": "Vortex a tube.",
                                "parameters": {"object": {"kind": "text", "required": True},
                                               "time": {"kind": "duration", "required": False}}}
    space = parse_action_space(raw, tmp_path / "action_space.yaml")
    program = {"stages": [{"monitor": [], "subtasks": [{"action": "vortex", "object": "tube", "time": "10s"}]}]}
    assert validate_program(program, space) == []
    schema = action_program_json_schema(space)
    assert "action.vortex" in schema["$defs"]
    assert list(jsonschema.Draft202012Validator(schema).iter_errors(program)) == []


def test_ranges_and_the_listed_symbols_validate_other_words_do_not():
    def one(body):
        return validate_program({"stages": [{"monitor": [], "subtasks": [body]}]})

    assert one({"action": "set_centrifuge", "force": "300-400g", "time": "5-10min", "temp": "4℃"}) == []
    assert one({"action": "set_centrifuge", "speed": "maximum speed", "time": "1min", "temp": "room temperature"}) == []
    assert one({"action": "set_device", "device": "heat block", "temp": "55-60℃"}) == []
    assert one({"action": "transfer_liquid", "source": "tube", "target": "new tube", "volume": "1-2mL"}) == []
    assert one({"action": "set_centrifuge", "speed": "fast", "time": "1min"}) != []
    assert one({"action": "set_device", "device": "heat block", "temp": "warm"}) != []
    mon = validate_program({"stages": [{"monitor": [{"type": "wait_time", "time": "overnight", "temp": "on ice"}], "subtasks": []}]})
    assert mon == []
