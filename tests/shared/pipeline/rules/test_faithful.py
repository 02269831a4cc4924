"""Faithful parse records of the rules backend (issue 9), on protocols written for these tests."""

import re
from itertools import pairwise

import pytest
from protoact.pipeline import run_pipeline
from protoact.pipeline.record import build_record
from protoact.pipeline.rules import RulesBackend, faithful
from protoact.pipeline.rules.faithful import MEASURED, _kind_of, value_problems
from protoact.provenance import uncovered_lines
from protoact.quantities import find_quantities

# Made-up texts of varied layout: a title, a materials list, a markdown table, numbered steps, a
# prose paragraph, a note and an alternative branch.
VARIED = """# Splitting a flask of fibroblasts

Materials:
- 10 mL PBS
- 0.05% trypsin

| Reagent | Amount |
|---|---|
| medium | 12 mL |

1. Aspirate the old medium from the T75 flask.
2. Wash the cells twice with 5 mL of PBS.
3. Add 2.5 mL of 0.05% trypsin and incubate at 37 °C for 4 min.
Note: do not leave the trypsin on for longer than ten minutes.
Alternatively, cells can be scraped off with a cell scraper.
The detached cells were collected into a 15 mL tube and were spun at 250 x g for 6 min, after which the supernatant was discarded.
4. Resuspend the pellet in 8 mL of fresh medium.
"""

ONE_LINE = "1. Remove the T75 flask from the incubator.\n"
RECIPE = "Lemon cake\n\n250 g butter\n3 eggs\nBeat the butter with the sugar until pale, then fold in the flour.\n"
CYCLING = "Thermal cycling\n| step | temperature | time |\n|---|---|---|\n| denaturation | 95 °C | 20 s |\n| extension | 72 °C | 1 min |\n"


def record(text, conventions="none", notes=None):
    return build_record(run_pipeline(text, notes, backend=RulesBackend(conventions), retriever=None, use_rag=False))


def _values(rec):
    for entry in rec["trace"]:
        _, _, s, field, i = entry["path"].split("/")
        body = rec["program"]["stages"][int(s)][field][int(i)]
        yield entry, body


def _bodies(rec):
    """The program items of a record, in program order."""
    return [b for _e, b in _values(rec)]


def _kinds(bodies):
    """The action of each subtask and the type of each monitor, in order."""
    return [b.get("action") or b.get("type") for b in bodies]


@pytest.mark.parametrize("text", [VARIED, ONE_LINE, RECIPE, CYCLING])
def test_record_shape_and_every_line_has_a_sentence_record(text):
    rec = record(text)
    assert set(rec) == {"program", "trace", "sentences", "notes", "warnings"}
    assert uncovered_lines(text, [tuple(s["span"]) for s in rec["sentences"]]) == []
    for s in rec["sentences"]:
        assert s["status"] in ("mapped", "not_procedural", "unsupported", "not_understood")
        if s["status"] == "mapped":
            assert s["items"]
        elif s["status"] != "not_understood":
            assert not s["items"]
        if s["status"] != "mapped":
            assert s["reason"]
    # one trace entry per program item, monitors included, in program order
    paths = [f"/stages/{i}/{f}/{j}" for i, st in enumerate(rec["program"]["stages"]) for f in ("monitor", "subtasks")
             for j in range(len(st[f]))]
    assert [t["path"] for t in rec["trace"]] == paths
    for t in rec["trace"]:
        for a, b in t["source"]:
            assert 0 <= a < b <= len(text)


def test_headings_lists_tables_notes_and_alternatives_are_not_procedural():
    rec = record(VARIED)
    by_text = {VARIED[s["span"][0]:s["span"][1]]: s for s in rec["sentences"]}
    assert by_text["# Splitting a flask of fibroblasts"]["status"] == "not_procedural"
    assert by_text["|---|---|"]["status"] == "not_procedural"
    note = next(s for t, s in by_text.items() if t.startswith("Note:"))
    assert note["status"] == "not_procedural" and "note" in note["reason"]
    alt = next(s for t, s in by_text.items() if t.startswith("Alternatively"))
    assert alt["status"] == "not_procedural" and "alternative" in alt["reason"]
    # the alternative branch gives no program item
    assert not any(tuple(alt["span"]) == tuple(src) for t in rec["trace"] for src in t["source"])
    wash = next(s for t, s in by_text.items() if t.startswith("2. Wash"))
    assert wash["status"] == "mapped"
    # The prose sentence is read: the cells go into the 15 mL tube, which is spun and emptied of its
    # supernatant (the planner's own move into "a centrifuge tube" is a convention, not stated, and
    # with conventions off it is not emitted, so no transfer runs the wrong way)
    prose = next(s for t, s in by_text.items() if t.startswith("The detached cells"))
    assert prose["status"] == "mapped" and prose["items"]
    bodies = _bodies(rec)
    assert {"action": "put_into_centrifuge", "object": "15 mL tube"} in bodies
    assert [b for b in bodies if b.get("action") == "transfer_liquid"] == [
        {"action": "transfer_liquid", "source": "T75 flask", "target": "15 mL tube"}]


@pytest.mark.parametrize("conventions", ["none", "biop2e"])
def test_every_text_value_span_really_contains_the_value(conventions):
    rec = record(VARIED, conventions)
    assert value_problems(VARIED, rec["trace"], rec["program"]) == []
    spun = [(e, b) for e, b in _values(rec) if b.get("action") == "set_centrifuge"]
    assert spun, "the prose centrifugation is in the program"
    entry, body = spun[0]
    assert body["force"] == "250g" and VARIED[slice(*entry["values"]["force"]["span"])] == "250 x g"


def test_none_never_writes_a_measured_value_the_text_lacks():
    text = "1. Add trypsin to the dish and incubate until the cells detach.\n2. Centrifuge the suspension.\n"
    rec = record(text, "none")
    stated = {q.canonical() for q in find_quantities(text)}
    for entry, body in _values(rec):
        for key, value in body.items():
            kind, _ = _kind_of(body, key)
            if kind in MEASURED and not str(value).startswith("appropriate"):
                assert str(value) in stated, (key, value)
            if key not in ("action", "type") and kind in MEASURED:
                assert entry["values"][key]["origin"] == "text"
    assert not any(o["origin"] == "convention" for e in rec["trace"] for o in e["values"].values())
    assert any("not emitted" in w or "no origin" in w for w in rec["warnings"])


def test_biop2e_marks_the_values_it_supplies_by_convention_name():
    text = "1. Add trypsin to the dish and incubate until the cells detach.\n2. Centrifuge the suspension.\n"
    rec = record(text, "biop2e")
    named = {o["convention"] for e in rec["trace"] for o in e["values"].values() if o["origin"] == "convention"}
    assert {"default_centrifuge_force", "default_volume"} <= named
    force = next(b["force"] for _, b in _values(rec) if b.get("action") == "set_centrifuge")
    assert force == "300g"
    implicit = [e for e in rec["trace"] if e.get("added_by", {}).get("convention") == "implicit_steps"]
    assert implicit, "put into / start the centrifuge are implicit items"


def test_one_line_protocol_is_parsed():
    rec = record(ONE_LINE)
    actions = [a["action"] for st in rec["program"]["stages"] for a in st["subtasks"]]
    assert actions == ["take_out_incubator"]
    assert rec["sentences"][0]["status"] == "mapped"


@pytest.mark.parametrize("text", [RECIPE, CYCLING])
def test_non_protocol_text_gets_records_saying_why_not_a_crash(text):
    rec = record(text)
    assert rec["program"] == {"stages": [{"monitor": [], "subtasks": []}]}
    assert all(s["status"] != "mapped" for s in rec["sentences"])
    assert any("program is empty" in w for w in rec["warnings"])


def test_recipe_operation_is_named_as_unsupported():
    rec = record(RECIPE)
    beat = next(s for s in rec["sentences"] if RECIPE[s["span"][0]:].startswith("Beat"))
    assert beat["status"] == "unsupported" and "beat" in beat["reason"]


def test_an_item_check_refusal_removes_the_item_and_records_why(monkeypatch):
    def no_discards(body, sentence):
        return "refused by the test check" if body.get("action") == "discard_medium" and re.search("old medium", sentence) else None

    monkeypatch.setattr(faithful, "ITEM_CHECKS", [no_discards])
    rec = record(VARIED)
    first = next(s for s in rec["sentences"] if VARIED[s["span"][0]:].startswith("1. Aspirate"))
    assert first["status"] == "not_understood" and "refused by the test check" in first["reason"]
    # no discard of that sentence is left (the wash of step 2 still removes its PBS)
    span = tuple(first["span"])
    assert not any(b.get("action") == "discard_medium" and any(a < span[1] and span[0] < z for a, z in e["source"])
                   for e, b in _values(rec))
    assert any("refused by the test check" in w for w in rec["warnings"])


def test_reviewer_note_revision_keeps_items_and_the_trace():
    text = "1. Wash the cells twice with 5 mL of PBS.\n2. Centrifuge at 300 x g for 5 min.\n"
    rec = record(text, "biop2e", notes="1. Centrifuge for 8 min instead of 5 min.\n")
    spin = next((e, b) for e, b in _values(rec) if b.get("action") == "set_centrifuge")
    assert spin[0]["source"], "the centrifugation keeps the source of its sentence"
    assert uncovered_lines(text, [tuple(s["span"]) for s in rec["sentences"]]) == []
    assert value_problems(text, rec["trace"], rec["program"]) == []


def test_a_value_that_contradicts_its_own_sentence_takes_no_origin_from_earlier_text():
    from protoact.pipeline.rules.faithful import origin_of

    text = "Rinse the dish with 5 ml PBS. Resuspend the cells in 0.5 ml medium. Spin again for 3 min."
    second = (text.index("Resuspend"), text.index(" Spin"))
    misread = {"action": "aspirate", "object": "medium", "amount": "5mL"}
    assert origin_of(misread, "amount", text, (second,), "none") is None
    right = origin_of({**misread, "amount": "0.5mL"}, "amount", text, (second,), "none")
    assert text[slice(*right.span)] == "0.5 ml"
    # a sentence that states no volume may carry one stated before it (the origin is where it was stated)
    third = (text.index("Spin"), len(text))
    carried = origin_of({"action": "aspirate", "object": "PBS", "amount": "5mL"}, "amount", text, (third,), "none")
    assert text[slice(*carried.span)] == "5 ml"


def _actions(rec):
    return [body.get("action") or body.get("type") for stage in rec["program"]["stages"]
            for body in (*stage["monitor"], *stage["subtasks"])]


SPIN = ("1. Move the cell suspension into a 15 mL conical tube.\n"
        "2. Spin it down at 250 x g for 4 minutes.\n"
        "3. Take up the pellet in 6 mL of warm medium.\n")


def test_a_stated_spin_runs_the_centrifuge_and_unloads_it_but_discards_nothing_with_conventions_off():
    rec = record(SPIN)
    actions = _actions(rec)
    for needed in ("put_into_centrifuge", "set_centrifuge", "start_device", "wait_time", "take_out_centrifuge"):
        assert needed in actions
    assert "discard_supernatant" not in actions  # the text does not say the supernatant goes
    observed = [b.get("observe", "") for stage in rec["program"]["stages"] for b in stage["monitor"]]
    assert not any("supernatant" in o for o in observed)  # nor that it was removed
    spin_items = {e["path"] for e, b in _values(rec) if b.get("action") in ("start_device", "take_out_centrifuge")}
    start = SPIN.index("2.")
    assert all(e["source"][0][0] == start for e in rec["trace"] if e["path"] in spin_items)


def test_biop2e_adds_the_supernatant_discard_after_a_spin():
    assert "discard_supernatant" in _actions(record(SPIN, "biop2e"))


def test_an_incubation_that_names_no_device_runs_on_an_unnamed_device_with_conventions_off():
    text = "1. Add 200 ul of binding buffer to the tube.\n2. Incubate the tube at 56 C for 12 minutes.\n"
    rec = record(text)
    actions = _actions(rec)
    assert not {"put_into_incubator", "set_incubator", "take_out_incubator"} & set(actions)
    assert {"put_into_device", "set_device", "start_device", "take_out_device"} <= set(actions)
    line = (text.index("2."), len(text) - 1)
    for entry, body in _values(rec):
        if "device" in body:
            assert body["device"] == faithful.UNNAMED_DEVICE, body  # never the CO2 incubator
            assert entry["values"]["device"] == {"origin": "text", "span": list(line)}
    setting = next(b for _e, b in _values(rec) if b.get("action") == "set_device")
    assert setting == {"action": "set_device", "device": faithful.UNNAMED_DEVICE, "temp": "56℃"}
    wait = next(b for _e, b in _values(rec) if b.get("type") == "wait_time")
    assert wait["time"] == "12min"
    second = next(s for s in rec["sentences"] if text[s["span"][0]:s["span"][1]].startswith("2."))
    assert second["status"] == "mapped"
    with_convention = record(text, "biop2e")
    assert "put_into_incubator" in _actions(with_convention)
    devices = [e["values"]["device"] for e, b in _values(with_convention) if b.get("device") == "incubator"]
    assert devices and all(v == {"origin": "convention", "convention": "incubation_device"} for v in devices)


def test_a_co2_level_or_a_named_incubator_states_the_device():
    for text in ("1. Incubate the plate at 37 C with 5% CO2 for 2 hours.\n",
                 "1. Put the plate in the incubator.\n2. Incubate at 37 C for 2 hours.\n"):
        rec = record(text)
        assert {"put_into_incubator", "start_device", "take_out_incubator"} <= set(_actions(rec))
        for entry, body in _values(rec):
            if body.get("device") == "incubator":
                assert entry["values"]["device"]["origin"] == "text"


def test_names_the_text_never_gives_are_written_as_unnamed_roles_with_conventions_off():
    text = "1. Add 3 ml of growth medium.\n2. Swirl gently.\n"
    rec = record(text)
    bodies = [b for _, b in _values(rec)]
    dispense = next(b for b in bodies if b.get("action") == "dispense")
    assert dispense["place"] == faithful.UNNAMED_CONTAINER  # the text never says which vessel
    for entry, body in _values(rec):
        for key, value in body.items():
            if key in ("action", "type"):
                continue
            assert key in entry["values"], f"{key}={value!r} has no origin"
    prepared = [b["prepare"] for b in bodies if b.get("type") == "resource_ready"]
    assert all("dish" not in p for p in prepared)
    assert any(b.get("place") == "culture dish" for b in (b for _, b in _values(record(text, "biop2e"))))


def test_a_named_container_is_kept_as_named():
    rec = record("1. Add 3 ml of growth medium to the T25 flask.\n")
    dispense = next(b for _, b in _values(rec) if b.get("action") == "dispense")
    assert dispense["place"] == "T25 flask"


def test_y0_lines_say_what_the_program_does_with_conventions_off():
    text = ("1. Add 2 ml of saline to the T25 flask.\n2. Incubate at 50 C for 10 minutes.\n"
            "3. Rinse the flask three times with 2 ml of saline.\n4. Spin the flask contents down at 200 x g for 3 min.\n")
    result = run_pipeline(text, None, backend=RulesBackend("none"), retriever=None, use_rag=False)
    y0 = result.rag.y0
    lines = [sub.text for _, sub in y0.iter_subtasks()]
    assert [sub.number for _, sub in y0.iter_subtasks()] == list(range(1, len(lines) + 1))
    assert all(sub.items for _, sub in y0.iter_subtasks())  # no line without a program item behind it
    written = "\n".join([*lines, *(b.monitor for b in y0.blocks)])
    assert "incubator" not in written.lower()  # the incubation names no device: never the CO2 incubator
    assert "Set the unnamed device to 50°C" in written and "10 min" in written
    assert "5 min" not in written and "culture dish" not in written  # no planner default shows
    repeat = next(line for line in lines if line.startswith("Repeat Subtasks"))
    first, last = (int(x) for x in re.findall(r"\d+", repeat)[:2])
    assert 1 <= first <= last <= len(lines)
    assert "saline" in lines[first - 1].lower()  # the replay starts at the rinse's first subtask
    biop2e = run_pipeline(text, None, backend=RulesBackend("biop2e"), retriever=None, use_rag=False).rag.y0
    assert "incubator" in "\n".join(sub.text for _, sub in biop2e.iter_subtasks()).lower()


# ----------------------------------------------------------------- stated settings (attach_stated_values)
def _items(rec):
    """(body, {key: the text its origin span points at}) of every program item."""
    text_of = rec["_text"]
    out = []
    for entry, body in _values(rec):
        spans = {k: text_of[v["span"][0]:v["span"][1]] for k, v in entry["values"].items() if v["origin"] == "text"}
        out.append((body, spans))
    return out


def _rec(text, conventions="none"):
    rec = record(text, conventions)
    rec["_text"] = text
    assert value_problems(text, rec["trace"], rec["program"]) == []
    return rec


def _one(items, label):
    found = [(b, s) for b, s in items if (b.get("action") or b.get("type")) == label]
    assert len(found) == 1, found
    return found[0]


def test_a_wait_carries_the_symbolic_temperature_its_sentence_states_with_its_span():
    text = "1. Leave the tube on the bench at room temperature for 12 min.\n2. Add 1 mL of PBS to the tube.\n"
    body, spans = _one(_items(_rec(text)), "wait_time")
    assert (body["time"], body["temp"]) == ("12min", "room temperature")
    assert spans["temp"] == "room temperature"


def test_biop2e_leaves_such_settings_out_by_its_named_convention():
    text = "1. Leave the tube on the bench at room temperature for 12 min.\n2. Add 1 mL of PBS to the tube.\n"
    body, _spans = _one(_items(_rec(text, "biop2e")), "wait_time")
    assert "temp" not in body
    from protoact import conventions as conv

    assert "paper_parameters_only" in conv.SETS["biop2e"] and "paper_parameters_only" not in conv.SETS["none"]


def test_a_centrifuge_run_carries_its_stated_temperature():
    text = "1. Spin the tube at 2,500 x g for 3 min at 4 °C.\n"
    body, spans = _one(_items(_rec(text)), "set_centrifuge")
    assert body == {"action": "set_centrifuge", "force": "2500g", "time": "3min", "temp": "4℃"}
    assert spans["temp"] == "4 °C"
    wait, _ = _one(_items(_rec(text)), "wait_time")
    assert "temp" not in wait  # one stated value fills one field: the run's, not the wait's too


def test_no_setting_is_attached_that_the_sentence_does_not_state():
    items = _items(_rec("1. Spin the tube at 2,500 x g for 3 min.\n"))
    assert all("temp" not in body for body, _s in items)


def test_a_liquid_transfer_and_a_shake_carry_their_stated_volume_speed_and_time():
    text = ("1. Add 200 µL of buffer to the tube.\n2. Transfer 40 µL of supernatant to a second tube.\n"
            "3. Add 1 mL of PBS to the flask and shake the flask at 120 rpm for 3 min.\n")
    items = _items(_rec(text))
    move, spans = _one(items, "transfer_liquid")
    assert (move["volume"], spans["volume"]) == ("40μL", "40 µL")
    shake, spans = _one(items, "shake")
    assert (shake["speed"], shake["time"]) == ("120r/min", "3min")
    assert (spans["speed"], spans["time"]) == ("120 rpm", "3 min")


def test_ranges_stay_ranges_and_a_symbolic_speed_is_the_runs_speed():
    text = ("1. Spin the lysate at 1,200-1,500 rpm for 4 min.\n2. Incubate the tube in the incubator at 55-60 °C for 20 min.\n"
            "3. Spin the tube at 300-400 x g for 6 min.\n4. Spin the tube at maximum speed for 2 min.\n")
    rec = _rec(text)
    runs = [(b, s) for b, s in _items(rec) if b.get("action") == "set_centrifuge"]
    assert [b.get("speed") or b.get("force") for b, _s in runs] == ["1200-1500r/min", "300-400g", "maximum speed"]
    assert [s.get("speed") or s.get("force") for _b, s in runs] == ["1,200-1,500 rpm", "300-400 x g", "maximum speed"]
    heat, spans = _one(_items(rec), "set_device")
    assert (heat["temp"], spans["temp"]) == ("55-60℃", "55-60 °C")


def test_a_run_the_validator_refuses_passes_its_temperature_to_the_wait_of_its_sentence():
    text = "1. Add 20 µL of salt solution to the tube.\n2. Spin at 4C for 30 minutes.\n3. Add 1 mL of PBS to the tube.\n"
    items = _items(_rec(text))
    assert not [b for b, _s in items if b.get("action") == "set_centrifuge"]  # no force or speed stated: not emitted
    wait, spans = _one(items, "wait_time")
    assert (wait["temp"], spans["temp"]) == ("4℃", "4C")


def test_an_incubation_in_a_named_device_runs_on_that_device():
    text = "1. Incubate the tube in a heat block at 95 C for 5 min.\n2. Keep the slides in the oven at 60 C for 2 hours.\n"
    rec = record(text)
    devices = {b.get("device") for _, b in _values(rec) if b.get("action") in ("put_into_device", "start_device", "take_out_device")}
    assert devices == {"heat block", "oven"}
    assert "put_into_incubator" not in _actions(rec)
    assert all(s["status"] == "mapped" for s in rec["sentences"])


def test_a_final_wait_is_kept_as_a_last_stage():
    rec = record("1. Add 200 ul of buffer to the tube.\n2. Leave it for 5 min at room temperature.\n")
    last = rec["program"]["stages"][-1]
    assert last["subtasks"] == [] and last["monitor"][0]["type"] == "wait_time" and last["monitor"][0]["time"] == "5min"


def test_an_amount_stated_in_words_is_written_as_stated_with_its_span():
    text = "1. Add an equal volume of chloroform to the tube.\n"
    rec = record(text)
    for entry, body in _values(rec):
        if body.get("action") in ("aspirate", "dispense"):
            assert body["amount"] == "equal volume"
            a, b = entry["values"]["amount"]["span"]
            assert text[a:b].lower() == "equal volume"
    assert value_problems(text, rec["trace"], rec["program"]) == []
    assert any(b.get("amount") == "2mL" for _, b in _values(record(text, "biop2e")))  # the BioP2E convention


# ------------------------------------------------------------------ stated holds
def _waits(rec):
    return [(entry, body) for entry, body in _values(rec) if body.get("type") == "wait_time"]


def test_a_hold_stated_after_an_addition_becomes_a_wait_before_the_next_step():
    text = "1. Rinse the slide in wash buffer for 5 min.\n2. Add 1 mL of PBS to the slide.\n"
    rec = record(text)
    waits = _waits(rec)
    assert len(waits) == 1
    entry, body = waits[0]
    assert body["time"] == "5min"
    start, end = entry["values"]["time"]["span"]
    assert text[start:end] == "5 min"
    assert entry["source"] == [[0, text.index("\n")]]
    stage = int(entry["path"].split("/")[2])
    # the rinse is in the stage before the wait; the next addition comes after it
    assert [a.get("object") for a in rec["program"]["stages"][stage - 1]["subtasks"]][:1] == ["wash buffer"]
    assert [a["amount"] for a in rec["program"]["stages"][stage]["subtasks"]] == ["1mL", "1mL"], "the next addition follows the wait"


def test_a_final_hold_on_ice_becomes_a_last_stage_with_its_temperature():
    text = "1. Add 200 µL of lysis buffer to the tube.\n2. Keep the tube on ice for 10 min.\n"
    rec = record(text)
    last = rec["program"]["stages"][-1]
    waits = [m for m in last["monitor"] if m["type"] == "wait_time"]
    assert waits and waits[0]["time"] == "10min" and waits[0]["temp"] == "on ice"
    (entry, _body), = _waits(rec)
    for key, written in (("time", "10 min"), ("temp", "on ice")):
        a, b = entry["values"][key]["span"]
        assert text[a:b] == written


@pytest.mark.parametrize("text", [
    "1. Add 1 mL of buffer to the tube and vortex for 10 s.\n",  # an action's own duration, not a hold
    "1. Add 1 mL of ethanol to the beads. Do not leave the beads in ethanol for 5 min or more.\n",  # forbidden
    "1. Add 50 µL of medium to the well every 30 min.\n",  # a frequency
    "1. Add 1 mL of stain to the slide (the stain keeps for 2 h).\n",  # an aside
])
def test_durations_that_are_no_hold_make_no_wait(text):
    assert _waits(record(text)) == []


def test_biop2e_adds_no_stated_hold():
    text = "1. Rinse the slide in wash buffer for 5 min.\n2. Move the slide to a clean dish.\n"
    assert _waits(record(text, conventions="biop2e")) == []


# ------------------------------------------------------------------ prohibitions, partial removal, storage
def test_a_prohibition_is_no_step_and_its_verb_is_not_run():
    text = "1. Add 1 mL of buffer to the tube.\n2. Do not vortex the tube.\n3. Mix gently by inversion, never vortex.\n"
    rec = record(text)
    actions = [a["action"] for st in rec["program"]["stages"] for a in st["subtasks"]]
    assert actions.count("shake") == 1, actions  # the inversion only
    second = next(s for s in rec["sentences"] if text[s["span"][0]:s["span"][1]].startswith("2."))
    assert second["status"] == "not_procedural" and "prohibition" in second["reason"]


def test_a_stated_part_of_the_supernatant_is_the_volume_removed():
    text = "1. Spin the tube at 500 x g for 5 min.\n2. Take off and discard just 35 µL of that supernatant.\n"
    rec = record(text)
    (entry, body), = [(e, b) for e, b in _values(rec) if b.get("action") == "discard_supernatant"]
    assert body["volume"] == "35μL"
    a, b = entry["values"]["volume"]["span"]
    assert text[a:b] == "35 µL"


def test_remove_and_discard_is_one_removal_that_keeps_its_stated_part():
    text = "1. Aspirate and discard the spent medium from the dish.\n2. Add 3 mL of buffer to the dish.\n" \
           "3. Remove and discard 250 µL of the buffer.\n"
    rec = record(text)
    removals = [b for b in _bodies(rec) if b.get("action") == "discard_medium"]
    assert len(removals) == 2
    assert "volume" not in removals[0] and removals[1]["volume"] == "250μL"


def test_an_explicit_discard_after_a_wash_by_spinning_is_emitted_with_conventions_off():
    rec = record("1. Wash the beads with 1 mL of lysis buffer by spinning in a tube (1 min at 3,000 rpm).\n"
                 "2. Discard the supernatant.\n")
    actions = [b.get("action") for b in _bodies(rec) if "action" in b]
    assert actions[actions.index("take_out_centrifuge"):] == ["take_out_centrifuge", "discard_supernatant"]
    assert [s["status"] for s in rec["sentences"]] == ["mapped", "mapped"]


def test_an_operation_done_before_another_keeps_its_own_settings():
    # the run after "before" states its own settings: it is its own clause, and the wait keeps its own time
    rec = record("1. Add 1 mL of buffer to the tube.\n2. Shake the tube for 15 s and leave for 3 min before "
                 "centrifugation at 9,000 g for 12 min at 4 °C.\n")
    (run,) = [b for b in _bodies(rec) if b.get("action") == "set_centrifuge"]
    assert run == {"action": "set_centrifuge", "force": "9000g", "time": "12min", "temp": "4℃"}
    assert {"type": "wait_time", "time": "3min"} in _bodies(rec)
    # one that states none points at the later step that says how: no run is made of it, and it is
    # recorded as a part not read
    rec = record("1. Let the water sit on the column for 2 minutes before centrifugation.\n2. Centrifuge at 8000 x g for 1 min.\n")
    runs = [b for b in _bodies(rec) if b.get("action") == "put_into_centrifuge"]
    assert len(runs) == 1
    assert {"type": "wait_time", "time": "2min"} in _bodies(rec)
    assert rec["sentences"][0]["unread"] == ["before centrifugation"]


def test_a_device_setting_takes_no_value_of_another_clause():
    # the spin's time and the spin's rpm are not the storage's or the incubation's settings
    rec = record("1. Spin at 12,000 rpm for 10 min, discard the supernatant; store the pellet at -20 °C.\n"
                 "2. Incubate at 4 °C for 16 hours before centrifuging the lysate at 10,000 × g (7000 rpm) for 30 min.\n")
    settings = [b for b in _bodies(rec) if b.get("action") == "set_device"]
    assert settings and all(set(b) <= {"action", "device", "temp"} for b in settings), settings


def test_an_inverted_microscope_inverts_nothing_and_culture_vessels_are_a_destination():
    rec = record("1. Add 2 mL of trypsin to the flask and watch the cells under an inverted microscope until they round up.\n"
                 "2. Add appropriate aliquots of the cell suspension to new culture vessels.\n")
    assert "shake" not in [b.get("action") for b in _bodies(rec)]
    dispenses = [b["place"] for b in _bodies(rec) if b.get("action") == "dispense"]
    assert dispenses[-1] == "new culture vessels"


def test_an_example_in_brackets_gives_no_value_and_a_pellet_by_centrifugation_is_a_spin():
    rec = record("1. Add 1.5 volumes of beads to the reaction (e.g. 75 µL beads to 50 µL reaction).\n"
                 "2. Pellet the remaining cells by centrifugation (e.g., 15 minutes at 5000 g).\n")
    program = str(rec["program"])
    assert "75μL" not in program and "5000g" not in program and "15min" not in program
    assert "put_into_centrifuge" in [b.get("action") for b in _bodies(rec)]


def test_an_elution_in_a_measured_liquid_adds_it_and_one_in_several_amounts_is_not_guessed():
    assert _added(_bodies(record("1. Elute the DNA from the beads into 25 µl of 10 mM Tris-HCl."))) == [
        ("10 mM Tris-HCl", "25μL", "unnamed container")]
    assert _added(_bodies(record("1. elute 40 uL EB, stand 1 min."))) == [("EB", "40μL", "unnamed container")]
    for text in ("1. Elute in 12 µl and 4 µl pre-warmed to 55 °C.", "1. Recover the phage by eluting in 2 × 40 µL of SM buffer."):
        rec = record(text)
        assert not _added(_bodies(rec)) and rec["sentences"][0]["status"] != "mapped"


def test_media_or_supers_pipetted_off_are_removed():
    rec = record("1. Pipette off media from the wells, gently but completely, using a P200.\n2. Spin 5 min at 500 x g.\n"
                 "3. Pipet off supers and discard them.\n")
    actions = [b.get("action") for b in _bodies(rec)]
    assert actions[0] == "discard_medium" and "discard_supernatant" in actions
    assert [s["status"] for s in rec["sentences"]] == ["mapped"] * 3


def test_an_operation_no_primitive_covers_is_unsupported_and_names_it():
    rec = record("1. Prepare 0.5 M EDTA.\n2. Label six tubes.\n3. Weigh 40 mg of tissue.\n")
    assert [(s["status"], s["reason"]) for s in rec["sentences"]] == [
        ("unsupported", f"no action primitive covers this operation ({verb!r})") for verb in ("prepare", "label", "weigh")]


def test_a_column_moved_into_a_fresh_tube_is_placed_there_and_a_no_break_space_keeps_the_tube_name():
    rec = record("1. Transfer the spin column into a fresh 2 ml collection tube.\n2. Move column to a clean 1.5\u00a0ml microfuge tube.\n")
    assert [(b["object"], b["place"]) for b in _bodies(rec) if b.get("action") == "pick_and_place"] == [
        ("spin column", "2 ml collection tube"), ("column", "clean 1.5 ml microfuge tube")]


def test_a_tube_taken_off_the_magnet_is_moved_to_the_workspace_and_nothing_is_drawn_off():
    rec = record("1. Place the tube on the magnetic rack for 2 min.\n2. Remove the tube from the magnetic rack.\n"
                 "3. Lift the plate off the ice.\n")
    moves = [b for b in _bodies(rec) if b.get("action") == "transfer"]
    assert moves == [{"action": "transfer", "object": "tube", "source": "magnetic rack", "target": "workspace"},
                     {"action": "transfer", "object": "plate", "source": "ice", "target": "workspace"}]
    assert not [b for b in _bodies(rec) if str(b.get("action")).startswith("discard")]


def test_an_upper_limit_is_no_length_and_a_line_opened_by_emphasis_is_its_own_sentence():
    rec = record("1. Keep the cells on ice until use (no longer than 2 h).\n2. Incubate for up to 5 min at room temperature.\n")
    assert not [b for b in _bodies(rec) if b.get("time") in ("2h", "5min")]
    text = "1. Briefly (<30 sec) centrifuge the tube.\n***Do not leave samples in the buffer >25 minutes.\n"
    rec = record(text)
    assert "put_into_centrifuge" in [b.get("action") for b in _bodies(rec)]
    assert "25min" not in str(rec["program"])
    assert [s["status"] for s in rec["sentences"]] == ["mapped", "not_procedural"]


def test_a_stated_total_sets_the_repeat_count():
    text = ("1. Add 10 mL of PBS to the pellet and resuspend.\n2. Centrifuge at 300 x g for 10 min.\n"
            "3. Aspirate the supernatant.\n4. Repeat steps 1-3 twice for a total of three washes.\n")
    (entry, body), = [(e, b) for e, b in _values(record(text)) if b.get("action") == "repeat"]
    assert body["count"] == "2"  # three washes in all: two more
    a, b = entry["values"]["count"]["span"]
    assert text[a:b].startswith("three")


def test_a_container_size_listed_with_another_is_no_amount():
    text = "1. Push the clarified lysate through a 0.45 µm filter unit, collecting it in a fresh 15 or 50 mL tube.\n"
    rec = record(text)
    assert value_problems(text, rec["trace"], rec["program"]) == []
    assert not any(v in ("15mL", "50mL") for _e, body in _values(rec) for v in body.values())


@pytest.mark.parametrize("text, time, temp", [
    ("1. Add 2 µL of enzyme to the tube.\n2. Incubate at 16 °C overnight or at room temperature for 2 hours.\n", "overnight", "16℃"),
    ("1. Add 2 µL of enzyme to the tube.\n2. Incubate for 45 min at room temperature, or else leave it at 8 °C until morning.\n",
     "45min", "room temperature"),
])
def test_alternative_settings_are_never_mixed_the_first_choice_is_read(text, time, temp):
    rec = record(text)
    waits = [body for _e, body in _waits(rec)]
    assert waits == [{"type": "wait_time", "time": time, "temp": temp}]


def test_a_step_of_which_only_its_materials_reached_the_program_is_not_mapped():
    # the second step's addition is refused (a weighed solid is no liquid to pipette): its resource check
    # alone is no step, so the sentence says it was not understood, and no stage of resource checks with
    # nothing to do is left behind
    text = "1. Spin the tube at 500 x g for 5 min.\n2. Add 0.5 g of agarose to the buffer.\n"
    rec = record(text)
    second = rec["sentences"][-1]
    assert text[second["span"][0]:second["span"][1]].startswith("2.")
    assert second["status"] == "not_understood" and second["reason"]
    for stage in rec["program"]["stages"]:
        assert stage["subtasks"] or any(m["type"] != "resource_ready" for m in stage["monitor"])


# ------------------------------------------------------------------ values carried from earlier
def test_an_earlier_equal_number_is_no_origin_for_a_sentence_that_does_not_refer_to_it():
    text = ("1. Add 2 mL of buffer to the flask.\n2. Add 1 volume of ethanol to the tube.\n"
            "3. Incubate the flask at 18 °C until colonies appear.\n")
    rec = record(text)
    amounts = [b["amount"] for _e, b in _values(rec) if b.get("action") == "aspirate"]
    assert amounts == ["2mL", "1 volume"]
    assert not any(b.get("CO2") for _e, b in _values(rec))


def test_a_spin_that_says_again_carries_the_earlier_settings():
    text = "1. Spin the tube at 400 x g for 4 min.\n2. Resuspend the pellet in 1 mL of buffer.\n3. Spin it again for 3 min.\n"
    rec = record(text)
    spins = [(e, b) for e, b in _values(rec) if b.get("action") == "set_centrifuge"]
    assert len(spins) == 2
    entry, body = spins[1]
    assert (body["force"], body["time"]) == ("400g", "3min")
    a, b = entry["values"]["force"]["span"]
    assert text[a:b] == "400 x g" and b < text.index("\n")


def test_a_spin_again_is_the_run_just_before_not_an_older_one_with_a_speed():
    rec = record("1. Spin 13k rpm 10 min.\n2. Load the supernatant onto the column, spin 1 min, discard the flow-through.\n"
                 "3. Spin again 1 min to dry.\n")
    # the spin before "again" gave no speed: the 13k rpm of step 1 is not carried over to it
    assert [b.get("speed") for b in _bodies(rec) if b.get("action") == "set_centrifuge"] == ["13000r/min"]


def test_a_bench_wait_takes_its_own_sentences_time_and_not_a_liquids_prewarming():
    text = ("1. Wash with 700 uL PE, spin 1 min; discard FT; spin again 1 min to dry.\n"
            "2. Elute with 30 uL EB (pre-warmed 55C), stand 1 min, spin 1 min.\n")
    rec = record(text)
    second = text.index("2.")
    waits = [(e, b) for e, b in _values(rec) if b.get("type") == "wait_time" and "device" not in b]
    (entry, body), = waits
    assert body == {"type": "wait_time", "time": "1min"}  # no 55 ℃: that is how warm the buffer was
    assert entry["values"]["time"]["span"][0] > second


def test_passive_prose_keeps_each_clause_its_own_time_and_a_time_reference_is_no_length():
    rec = record("After 4 min at room temperature, 150 µl chloroform was added, the tubes were shaken for 20 s and left "
                 "for a further 2 min before centrifugation at 11,000 g for 12 min at 4 °C.")
    bodies = _bodies(rec)
    assert {"action": "shake", "object": "tubes", "time": "20s"} in bodies  # not the "4 min" after which it is done
    assert [b for b in bodies if b.get("type") == "wait_time" and "device" not in b][0]["time"] == "2min"
    assert [b for b in bodies if b.get("action") == "set_centrifuge"] == [
        {"action": "set_centrifuge", "force": "11000g", "time": "12min", "temp": "4℃"}]
    # "inverting every 1-2 minutes" says how often, not how long
    rec = record("1. Invert the tube to mix and incubate for 10 minutes, inverting the tube every 1-2 minutes.")
    assert all(b.get("time") != "1-2min" for b in _bodies(rec))


def test_a_hold_written_before_the_operations_read_from_its_sentence_is_not_waited_after_them():
    # the fixing is not read; its 15 min comes before the washes, so no wait of 15 min follows them
    rec = record("1. Fix the cells in 4% PFA for 12 min at room temperature, followed by three washes in PBS.\n")
    assert not [b for b in _bodies(rec) if b.get("type") == "wait_time"]
    # a hold in the clause of the operation read is still its wait ("0.1%" and "1." are no clause breaks)
    rec = record("1. Wash for 8 minutes with PBS containing 0.05% Tween-20.\n")
    assert {"type": "wait_time", "time": "8min"} in _bodies(rec)


def test_a_hold_in_a_part_not_read_before_the_operation_read_is_not_waited_after_it():
    # the settling is no operation read, and the removal read comes after it: a wait of 5 min after the
    # removal would be out of order; the settling stays listed as a part not read
    rec = record("1. Let the beads settle for 5 min and then remove the supernatant.\n")
    assert not [b for b in _bodies(rec) if b.get("type") == "wait_time"]
    assert [s["unread"] for s in rec["sentences"]] == [["Let the beads settle for 5 min"]]
    # written after the removal, the same hold is its wait
    rec = record("1. Remove the supernatant and let the tube stand for 5 min.\n")
    assert {"type": "wait_time", "time": "5min"} in _bodies(rec)


def test_a_timed_hold_at_a_temperature_is_a_run_or_a_wait():
    text = "1. Add 10 µL of loading dye to the sample.\n2. Heat for 10 minutes at 95°C.\n3. Cool on ice for 2 minutes.\n"
    rec = record(text)
    actions = _actions(rec)
    # heating needs a device the text does not name: the unnamed one, loaded, set, started, unloaded
    assert [a for a in actions if a.endswith("_device")] == ["put_into_device", "set_device", "start_device", "take_out_device"]
    setting = next(b for _e, b in _values(rec) if b.get("action") == "set_device")
    assert setting["temp"] == "95℃" and setting["device"] == faithful.UNNAMED_DEVICE
    waits = [b for _e, b in _waits(rec)]
    assert {"type": "wait_time", "time": "10min", "device": faithful.UNNAMED_DEVICE} in waits
    assert {"type": "wait_time", "time": "2min", "temp": "on ice"} in waits  # cooling on ice is a wait on the bench
    assert all(s["status"] == "mapped" for s in rec["sentences"])


@pytest.mark.parametrize("step, expected", [
    ("Vortex the tube briefly.", "shake"),
    ("Invert the tube five times.", "shake"),
    ("Mix well.", "shake"),
    ("Mix by pipetting up and down.", "resuspension"),
])
def test_mixing_a_closed_vessel_is_a_shake_and_mixing_by_pipetting_a_resuspension(step, expected):
    rec = record(f"1. Add 10 µL of buffer to the tube.\n2. {step}\n")
    assert _actions(rec)[-1] == expected


def test_mixing_stated_amounts_of_two_liquids_is_no_shake():
    rec = record("1. Mix 10 µL of solution A with 20 µL of solution B.\n")
    assert "shake" not in _actions(rec)


def test_a_state_described_with_things_the_text_never_names_is_left_out():
    rec = record("1. Filter the lysate through a 0.45 µm syringe filter.\n")
    assert "filter_cell_suspension" in _actions(rec)
    states = [b["observe"] for _e, b in _values(rec) if b.get("type") == "visual_state"]
    assert not any("culture dish" in s or "cell suspension" in s for s in states), states


TABLE_STEPS = """| Step | Action | Volume | Time |
|---|---|---|---|
| 1 | Aspirate the old medium from the 6-well plate | all | - |
| 2 | Add trypsin to each well | 0.5 mL | - |
| 3 | Spin the cells at 300 g | - | 5 min |
"""


def test_each_row_of_a_table_of_steps_is_its_own_step_with_its_own_values():
    rec = record(TABLE_STEPS)
    spin = next((e, b) for e, b in _values(rec) if b.get("action") == "set_centrifuge")
    assert spin[1] == {"action": "set_centrifuge", "force": "300g", "time": "5min"}
    row = (TABLE_STEPS.index("| 3 |"), TABLE_STEPS.index("| 3 |") + len("| 3 | Spin the cells at 300 g | - | 5 min |"))
    assert spin[0]["source"] == [list(row)]
    for key in ("force", "time"):  # each value from its own row
        a, b = spin[0]["values"][key]["span"]
        assert row[0] <= a < b <= row[1]
    adds = [b for _e, b in _values(rec) if b.get("action") == "add_reagent_to_plate"]
    assert adds and adds[0]["volume"] == "0.5mL"
    statuses = [s["status"] for s in rec["sentences"]]
    assert statuses[:2] == ["not_procedural", "not_procedural"] and statuses[2:] == ["mapped"] * 3


def test_bench_shorthand_is_read_and_values_stay_in_their_own_clause():
    text = "- spin 5' @ 1200rpm\n- aspirate sup, resusp in 1ml media\n"
    rec = record(text)
    bodies = _bodies(rec)
    spin = next(b for b in bodies if b.get("action") == "set_centrifuge")
    assert spin["time"] == "5min" and spin["speed"] == "1200r/min"
    discard = next(b for b in bodies if b.get("action") in ("discard_supernatant", "discard_medium"))
    assert discard == {"action": "discard_supernatant", "object": faithful.UNNAMED_CONTAINER}  # all of it, not 1 mL
    assert "resuspension" in _actions(rec)
    assert [b["amount"] for b in bodies if b.get("action") == "aspirate"] == ["1mL"]


@pytest.mark.parametrize("bench", ["room temp", "RT", "ambient temperature"])
def test_an_incubation_at_room_temperature_in_any_spelling_is_a_hold_on_the_bench(bench):
    rec = record(f"1. Add 100 µL of buffer to the tube.\n2. Incubate at {bench} for 15 minutes.\n")
    bodies = _bodies(rec)
    assert not [b for b in bodies if "device" in b]  # no device the text does not name
    assert {"type": "wait_time", "time": "15min", "temp": "room temperature"} in bodies


def test_a_fridge_is_a_named_cold_store_and_what_can_now_be_stored_there_is_no_step():
    rec = record("1. Add 100 µL of buffer to the tube.\n2. Store the tube in the fridge.\n")
    assert {"action": "put_into_device", "device": "fridge", "object": "tube"} in _bodies(rec)
    rec = record("1. Add 100 µL of buffer to the tube.\n2. The tube can now be stored in the fridge.\n")
    assert not [b for b in _bodies(rec) if "device" in b]
    assert rec["sentences"][1]["status"] == "not_procedural"


@pytest.mark.parametrize("text", [
    "1. Aspirate the medium from the flask.\n2. Rinse with 3 mL DPBS, discard rinse.\n",
    "| Step | Action | Volume | Notes |\n|---|---|---|---|\n| 1 | Aspirate the medium from the flask | | |\n"
    "| 2 | Rinse with DPBS | 3 mL | discard rinse |\n"])
def test_discarding_the_rinse_is_the_rinse_s_own_removal_not_a_second_rinse(text):
    rec = record(text)
    bodies = _bodies(rec)
    assert [b["amount"] for b in bodies if b.get("action") == "aspirate"] == ["3mL"]  # no rinse of an unnamed liquid
    assert _actions(rec).count("discard_medium") == 2  # the medium, then the rinse once


@pytest.mark.parametrize("step, liquid, volume", [
    ("Cells were detached with 2 ml of TrypLE for 5 minutes at 37 °C.", "TrypLE", "2mL"),
    ("Dissociate the cells using 1 ml of Accutase for 5 minutes at 37 °C.", "Accutase", "1mL"),
    ("Incubate the cells with 1 ml of primary antibody for 1 h at 37 °C.", "primary antibody", "1mL"),
])
def test_a_treatment_with_a_measured_liquid_adds_it_then_holds_for_the_time_stated(step, liquid, volume):
    rec = record(f"1. Aspirate the medium from the flask.\n2. {step}\n")
    bodies = _bodies(rec)
    assert [(b["object"].lower(), b["amount"]) for b in bodies if b.get("action") == "aspirate"] == [(liquid.lower(), volume)]
    assert {"action": "set_device", "device": faithful.UNNAMED_DEVICE, "temp": "37℃"} in bodies
    waits = [b for b in bodies if b.get("type") == "wait_time"]
    assert [w["time"] for w in waits] == [{"TrypLE": "5min", "Accutase": "5min"}.get(liquid, "1h")]
    assert "values_left_out" not in rec["sentences"][1]


def test_a_treatment_naming_several_measured_liquids_adds_none_of_them():
    rec = record("1. Block the membrane in 20 ml of TBS-T with 200 µl of blocking solution for 1 h.\n")
    assert not [b for b in _bodies(rec) if b.get("action") == "aspirate"]


def test_a_removal_from_a_vessel_holding_cells_just_resuspended_is_refused():
    # the well the coating is removed from is not read as a vessel; the removal would fall on the tube of
    # resuspended cells, discarding them
    text = ("1. Centrifuge the 15 mL tube at 200 x g for 3 min.\n2. Aspirate the supernatant.\n"
            "3. Resuspend the cells in 2 mL of medium.\n4. Aspirate the coating solution from one well.\n")
    rec = record(text)
    assert "discard_medium" not in _actions(rec)
    last = rec["sentences"][-1]
    assert last["status"] == "not_understood" and "resuspended" in last["reason"]
    # once the cells are spun down again, the supernatant may go
    rec = record(text.replace("4. Aspirate the coating solution from one well.", "4. Centrifuge at 200 x g for 3 min.\n5. Aspirate the medium."))
    assert _actions(rec)[-1] == "discard_medium"


@pytest.mark.parametrize("step", ["Remove the top layer and transfer to a new 2 ml tube.",
                                  "Aspirate the upper phase, then pipette into a new 2 ml tube."])
def test_a_removal_then_a_move_with_its_object_elided_moves_what_was_removed(step):
    rec = record(f"1. {step}\n")
    assert [b for b in _bodies(rec) if "action" in b] == [
        {"action": "transfer_liquid", "source": faithful.UNNAMED_CONTAINER, "target": "new 2 ml tube"}]
    assert rec["sentences"][0]["status"] == "mapped"
    # with nothing removed before it, a move of nothing named reads nothing
    rec = record("1. Transfer to a new 2 ml tube.\n")
    assert not [b for b in _bodies(rec) if b.get("action") == "transfer_liquid"]


@pytest.mark.parametrize("step", ["Remove the medium from each well.", "Aspirate each well.",
                                  "Aspirate the liquid from all wells."])
def test_taking_liquid_out_of_the_wells_is_a_removal_never_an_addition(step):
    rec = record(f"1. Add 100 µl of medium to each well of the plate.\n2. {step}\n")
    actions = _actions(rec)
    assert actions.count("add_reagent_to_plate") == 1 and actions[-1] == "discard_medium"
    assert [s["status"] for s in rec["sentences"]] == ["mapped", "mapped"]


def test_bench_shorthand_aspirate_resuspend_trypsin_and_a_bare_hold_are_read():
    text = ("- asp media\n- 2ml tryp, 37C 3-5 min\n- +8ml DMEM, pipette up/down x5\n- spin 300g 5'\n"
            "- asp sup, resus 10ml fresh media\n")
    rec = record(text)
    bodies = _bodies(rec)
    assert [a for a in _actions(rec) if a != "resource_ready"][0] == "discard_medium"  # "asp media"
    assert {"action": "aspirate", "object": "tryp", "amount": "2mL"} in bodies
    assert {"type": "wait_time", "time": "3-5min", "device": faithful.UNNAMED_DEVICE} in bodies  # "37C 3-5 min"
    assert {"action": "set_device", "device": faithful.UNNAMED_DEVICE, "temp": "37℃"} in bodies
    assert _actions(rec).count("resuspension") == 2  # "pipette up/down", "resus 10ml"
    assert all(s["status"] == "mapped" and not s.get("unread") for s in rec["sentences"])
    # the settings listed after a run are that run's, not a hold of their own
    rec = record("1. Spin on the rotor at 13,800g, 17°C, 20 minutes.\n")
    assert not [b for b in _bodies(rec) if b.get("device") == faithful.UNNAMED_DEVICE]
    assert {"action": "set_centrifuge", "force": "13800g", "temp": "17℃", "time": "20min"} in _bodies(rec)


def test_a_short_form_before_a_name_ends_no_sentence():
    rec = record("1. Dispense 1 mL aliquots into cryovials.\n2. Place the vials in a Mr. Frosty container and transfer "
                 "to a -80 °C freezer overnight.\n")
    assert len(rec["sentences"]) == 2  # "Mr." ends no sentence
    assert {"action": "set_device", "device": "freezer", "temp": "-80℃", "time": "overnight"} in _bodies(rec)


@pytest.mark.parametrize("line, status", [
    ("DMSO is toxic to cells at room temperature.", "not_procedural"),  # a statement about a thing
    ("Colonies will appear in 3-10 days.", "not_procedural"),
    ("A split ratio of 1:4 is recommended.", "not_procedural"),  # advice, no operation done
    ("The grid is then blotted with filter paper.", "unsupported"),  # an operation told in the present passive
    ("The lysate is heated to 65 °C for 10 min.", "mapped"),  # (one the passive rewrite reads)
])
def test_a_statement_is_no_instruction_but_a_passive_operation_is_one(line, status):
    rec = record(f"1. Add 100 µL of buffer to the tube.\n2. {line}\n")
    assert rec["sentences"][1]["status"] == status


def test_moving_named_vials_into_liquid_nitrogen_moves_them_to_storage():
    rec = record("1. Dispense 1 mL aliquots into cryovials.\n2. The next day, move the vials into liquid nitrogen.\n")
    assert {"action": "transfer", "object": "vials", "source": "workspace", "target": "liquid nitrogen"} in _bodies(rec)
    assert rec["sentences"][1]["status"] == "mapped"


def test_a_table_pasted_with_tabs_is_read_row_by_row_with_its_reagent_and_incubation_columns():
    text = ("Step\tReagent\tVolume\tIncubation\n1\tRemove medium\t\t\n2\tTrypsin-EDTA 0.25%\t1 mL\t5 min, 37 °C\n"
            "3\tCentrifuge\t\t5 min, 300 x g\n4\tResuspend in medium\t10 mL\t\n")
    rec = record(text)
    bodies = _bodies(rec)
    assert [s["status"] for s in rec["sentences"]] == ["not_procedural", "mapped", "mapped", "mapped", "mapped"]
    # a reagent with its amount is added; the incubation column holds it at 37 °C for 5 min
    assert {"action": "aspirate", "object": "Trypsin-EDTA 0.25%", "amount": "1mL"} in bodies
    assert {"type": "wait_time", "time": "5min", "device": faithful.UNNAMED_DEVICE} in bodies
    assert {"action": "set_device", "device": faithful.UNNAMED_DEVICE, "temp": "37℃"} in bodies
    # the spin's settings stay the spin's
    assert {"action": "set_centrifuge", "force": "300g", "time": "5min"} in bodies
    assert _actions(rec).count("put_into_device") == _actions(rec).count("take_out_device") == 1


def test_a_liquid_named_before_its_amount_is_added_and_alternative_amounts_are_not_chosen():
    rec = record("1. Add RNase inhibitor 1 µL.\n")  # bench notes: the name, then its amount
    assert {"action": "aspirate", "object": "RNase inhibitor", "amount": "1μL"} in _bodies(rec)
    # two amounts offered as alternatives settle neither, and a vessel's size is no amount: the amount is left
    # symbolic, and both alternatives are listed as left out
    rec = record("1. Add 20 or 40 µL of lysate to the 2 mL tube.\n")
    assert [b["amount"] for b in _bodies(rec) if b.get("action") == "aspirate"] == ["appropriate volume"]
    assert [v["text"] for v in rec["sentences"][0]["values_left_out"]] == ["20", "40 µL"]
    rec = record("1. Add 2 ml of broth.\n2. Keep the flask for 2 days at 30 °C or 32 °C.\n")
    assert not [b for b in _bodies(rec) if "temp" in b]  # neither temperature is the step's


@pytest.mark.parametrize("step", ["Add a 50-µL aliquot of the lysate to the tube.", "Add a 50- µL drop of the lysate to the tube."])
def test_an_aliquot_or_drop_of_a_stated_size_is_that_amount_of_the_liquid(step):
    rec = record(f"1. {step}\n")
    assert {"action": "aspirate", "object": "lysate", "amount": "50μL"} in _bodies(rec)
    assert not faithful.value_problems(f"1. {step}\n", rec["trace"], rec["program"])  # the spans state the values


def test_placing_a_sample_on_ice_or_at_a_temperature_for_a_time_is_a_hold():
    text = "1. Add 100 µL of buffer to the tube.\n2. Place the sample tube on ice for 25 minutes.\n3. Place it at 42°C for 50 minutes.\n"
    rec = record(text)
    waits = [b for _e, b in _waits(rec)]
    assert {"type": "wait_time", "time": "25min", "temp": "on ice"} in waits
    assert {"type": "wait_time", "time": "50min", "device": faithful.UNNAMED_DEVICE} in waits
    setting = next(b for _e, b in _values(rec) if b.get("action") == "set_device")
    assert setting["temp"] == "42℃"
    assert all(s["status"] == "mapped" for s in rec["sentences"])


def test_culture_and_dilution_as_nouns_are_liquids_not_operations():
    rec = record("1. Move 1 mL of the overnight culture into a sterile cryovial.\n2. Add 150 µL of each prepared sample dilution into the plate.\n")
    actions = _actions(rec)
    assert not {"put_into_incubator", "set_incubator", "put_into_device", "cell_dilution"} & set(actions), actions
    drawn = [b for _e, b in _values(rec) if b.get("action") == "aspirate"]
    assert drawn == [{"action": "aspirate", "object": "prepared sample dilution", "amount": "150μL"}]


@pytest.mark.parametrize("step", [
    "Add 500 µL of 0.2 µm filtered 1% BSA to the tube.",  # a filtered liquid is added, not filtered
    "Layer 8 µg of plasmid onto a caesium density gradient before the ultracentrifuge run.",  # no dilution series
])
def test_participles_and_compound_nouns_are_not_read_as_operations(step):
    actions = _actions(record(f"1. {step}\n"))
    assert not {"filter_cell_suspension", "gradient_dilution"} & set(actions), actions


def test_filtering_through_a_strainer_is_still_filtering():
    assert "filter_cell_suspension" in _actions(record("1. Pass the lysate through a 40 µm cell strainer into a new tube.\n"))


def test_no_seeding_calculation_state_the_text_does_not_ask_for():
    rec = record("1. Count the cells.\n2. Seed 2e5 cells per well in a 6-well plate.\n")
    assert "cell_seed" in _actions(rec)
    assert not any("V mL" in b.get("observe", "") for _e, b in _values(rec))
    assert any("V mL" in b.get("observe", "") for _e, b in _values(record("1. Count the cells.\n2. Seed 2e5 cells per well in a 6-well plate.\n", "biop2e")))


def test_a_brief_spin_at_a_symbolic_speed_is_a_run_with_that_speed():
    rec = record("1. Spin the tube briefly at maximum speed.\n")
    spin = next(b for _e, b in _values(rec) if b.get("action") == "set_centrifuge")
    assert spin["speed"] == "maximum speed" and spin["time"] == "appropriate time"  # no time is made up


def test_an_addition_joined_to_a_spin_by_and_is_both_and_states_no_removal():
    rec = record("1. Pipette 150 µL of rinse buffer onto the column and spin for 1 minute at 12,000 x g.\n"
                 "2. Centrifuge the column again.\n")
    actions = [b["action"] for _e, b in _values(rec) if "action" in b]
    assert actions[:2] == ["aspirate", "dispense"] and "set_centrifuge" in actions, actions
    assert not any("removed" in str(b.get("observe", "")) for _e, b in _values(rec))
    text = "1. Pipette 150 µL of rinse buffer onto the column and spin for 1 minute at 12,000 x g.\n"
    start = next(e for e, b in _values(record(text + "2. Centrifuge the column again.\n")) if b.get("action") == "start_device")
    assert start["values"]["device"]["span"][1] <= len(text)  # "spin" names it in its own sentence, not step 2


@pytest.mark.parametrize("step, not_wanted", [
    ("Add 300 µL of lysis buffer to the resuspended pellet.", "resuspension"),
    ("Incubate the resuspended beads for 3 minutes at room temperature.", "resuspension"),
    ("Incubate the slides with 0.3% Triton diluted in PBS for 20 minutes.", "cell_dilution"),
])
def test_a_participle_that_describes_a_thing_is_no_operation(step, not_wanted):
    assert not_wanted not in _actions(record(f"1. {step}\n"))


def test_pellet_opening_a_clause_with_a_force_is_a_spin_before_the_discard():
    actions = _actions(record("1. Pellet the beads at 400 g for 45 seconds and discard the supernatant.\n"))
    assert actions.index("set_centrifuge") < actions.index("discard_supernatant"), actions


@pytest.mark.parametrize("step", ["Add the cap to the tube.", "Add 2.5 g of agarose to the bottle."])
def test_a_solid_or_weighed_thing_is_never_pipetted_and_the_line_goes_whole(step):
    rec = record(f"1. {step}\n")
    assert not {"aspirate", "dispense"} & set(_actions(rec))
    assert rec["sentences"][0]["status"] == "not_understood"


def test_store_at_a_cold_temperature_is_a_cold_store_with_no_invented_device_or_time():
    rec = record("1. Store the eluted plasmid at -20 °C for up to three months.\n")
    bodies = [b for _e, b in _values(rec) if "action" in b]
    assert [b["action"] for b in bodies] == ["put_into_device", "set_device"]
    assert bodies[1] == {"action": "set_device", "device": faithful.UNNAMED_DEVICE, "temp": "-20℃"}  # an upper limit is no time


def test_placing_a_container_somewhere_is_pick_and_place_and_a_liquid_is_not():
    rec = record("1. Place the sample tube on ice for 3 minutes.\n")
    assert {"action": "pick_and_place", "object": "sample tube", "place": "ice"} in [b for _e, b in _values(rec)]
    assert {"type": "wait_time", "time": "3min", "temp": "on ice"} in [b for _e, b in _values(rec)]
    assert "pick_and_place" not in _actions(record("1. Place 4 mL of medium into the dish.\n"))
    assert "pick_and_place" not in _actions(record("1. Place the plate in the dark for 15 minutes.\n"))


def test_a_sentence_with_a_part_no_operation_was_read_from_says_so():
    rec = record("1. Take 2 mL of the starter culture and centrifuge at 9,000 x g for 3 minutes.\n")
    s = rec["sentences"][0]
    assert s["status"] == "mapped" and s["unread"] == ["Take 2 mL of the starter culture"]
    assert "partly mapped" in s["reason"]
    assert "unread" not in record("1. Centrifuge at 9,000 x g for 3 minutes.\n")["sentences"][0]


def test_the_sentence_own_container_is_kept_when_the_planner_names_it_longer():
    rec = record("1. Add 6 mL of medium to the dish.\n")
    assert {"action": "dispense", "place": "dish", "amount": "6mL"} in [b for _e, b in _values(rec)]


def test_rotating_on_a_loaded_rotator_is_that_device_run_with_its_settings():
    rec = record("1. Put the tubes on a tube rotator and rotate them at 4 °C for 2 hours.\n")
    setting = next(b for _e, b in _values(rec) if b.get("action") == "set_device")
    assert setting == {"action": "set_device", "device": "rotator", "temp": "4℃", "time": "2h"}


def test_a_wash_in_the_microfuge_names_its_liquid_and_spins():
    rec = record("1. Wash the pellet twice with 250 µL of 80% ethanol in the microfuge for 3 min at 4 °C.\n")
    bodies = _bodies(rec)
    assert {"action": "aspirate", "object": "80% ethanol", "amount": "250μL"} in bodies
    assert "put_into_centrifuge" in _actions(rec)


def test_a_concentration_in_a_liquid_name_is_no_weighed_solid():
    rec = record("1. Add 1 mL of lysis buffer holding 200 µg/mL proteinase K to the tube.\n")
    assert "aspirate" in _actions(rec) and rec["sentences"][0]["status"] == "mapped"


BENCH_NOTES = """Miniprep, quick notes

1) Pellet 3 ml of the overnight culture, 2 min 13k.
2) Tip off sup. Resusp pellet in 200 ul P1, vortex till no clumps.
3) + 200 ul P2, invert 5x.
4) Wash w/ 700 ul PE, spin 1 min, discard FT.
"""


def test_bench_notes_shorthand_is_read_with_its_kit_buffers():
    rec = record(BENCH_NOTES)
    bodies = _bodies(rec)
    actions = [b.get("action") for b in bodies if "action" in b]
    assert actions[0] == "put_into_centrifuge"  # "pellet ..., 2 min" is a spin (its "13k" is no unit: no setting)
    assert "set_centrifuge" not in actions
    assert actions.index("discard_supernatant") < actions.index("resuspension")  # "tip off sup."
    for code, volume in (("P1", "200μL"), ("P2", "200μL"), ("PE", "700μL")):
        assert {"action": "aspirate", "object": code, "amount": volume} in bodies
    # no "FT removed" state for a discard that is not in the program
    removed = [b for b in bodies if "removed" in str(b.get("observe", ""))]
    assert not removed or "discard_supernatant" in actions


def test_passive_prose_coordinated_participle_is_its_own_step():
    rec = record("The digest was passed through a 70 µm strainer into a 50 ml tube and centrifuged at 60 x g for 4 minutes at 4 °C.\n")
    actions = _actions(rec)
    assert "filter_cell_suspension" in actions and "set_centrifuge" in actions, actions


def test_a_markdown_heading_is_never_planned():
    rec = record("## Seeding a 12-well plate\n\n1. Aspirate the medium from the flask.\n")
    assert "cell_seed" not in _actions(rec)
    assert rec["sentences"][0]["status"] == "not_procedural"


def test_a_title_and_labelled_section_headings_are_never_planned_but_a_bench_line_is_read():
    rec = record("Counting and seeding HEK cells\n\nA. Counting\n1. Mix 10 µL of cells with 10 µL of trypan blue.\n"
                 "B. Seeding\n2. Dispense 1 mL per well into a 12-well plate.\nFlash freeze the spare cells in liquid nitrogen\n")
    by_text = {s["span"][0]: s for s in rec["sentences"]}
    text = ("Counting and seeding HEK cells\n\nA. Counting\n1. Mix 10 µL of cells with 10 µL of trypan blue.\n"
            "B. Seeding\n2. Dispense 1 mL per well into a 12-well plate.\nFlash freeze the spare cells in liquid nitrogen\n")
    for heading in ("Counting and seeding HEK cells", "A. Counting", "B. Seeding"):
        assert by_text[text.index(heading)]["status"] == "not_procedural"
        assert by_text[text.index(heading)]["reason"] == "title or heading"
        start = text.index(heading)
        assert not any(a < start + len(heading) and start < b for e in rec["trace"] for a, b in e["source"])
    # a line that opens with a verb the lexicon lacks is an instruction, not a heading
    assert by_text[text.index("Flash")]["status"] != "not_procedural"
    # a one-line text is a step, whatever it looks like
    assert record("Counting of the cells")["sentences"][0].get("reason") != "title or heading"


TABLE_WITH_VOLUMES = """| Step | Action | Volume | Notes |
|---|---|---|---|
| 1 | Rinse with HBSS | 4 mL | swirl gently |
| 2 | Add Accutase and incubate at 37 °C | 1.5 mL | 6 min |
| 3 | Neutralise with growth medium | 5 mL | pipette up and down |
"""


def test_a_volume_column_goes_to_the_row_liquid_and_a_wash_swirl_is_one_agitation():
    rec = record(TABLE_WITH_VOLUMES)
    bodies = _bodies(rec)
    assert {"action": "aspirate", "object": "HBSS", "amount": "4mL"} in bodies
    assert {"action": "aspirate", "object": "Accutase", "amount": "1.5mL"} in bodies
    assert {"action": "aspirate", "object": "growth medium", "amount": "5mL"} in bodies
    assert [b.get("action") for b in bodies].count("shake") == 1  # the rinse's swirl, once
    wait = next(b for b in bodies if b.get("type") == "wait_time")
    assert wait["time"] == "6min"


def test_a_wash_before_a_stated_spin_removes_nothing_before_it():
    rec = record("1. Pour off the supernatant, wash the pellet in 0.8 mL of 70% ethanol, vortex briefly and centrifuge at 8,000 × g for 4 min.\n")
    actions = [b["action"] for _e, b in _values(rec) if "action" in b]
    # the ethanol is added, mixed and spun; nothing is drawn off before the spin, and the spin's
    # supernatant is not discarded unless the text says so
    assert actions[actions.index("dispense"):] == ["dispense", "shake", "put_into_centrifuge", "set_centrifuge",
                                                   "start_device", "take_out_centrifuge"], actions
    assert "discard_medium" not in actions


def test_a_quantity_of_another_clause_before_the_spin_is_not_the_run_s():
    rec = record("1. Chill with 0.4 mL isopropanol for 12 min on ice, and spin again at 11,000 g.\n")
    run = [b for _e, b in _values(rec) if b.get("action") == "set_centrifuge" or b.get("device") == "centrifuge"]
    assert run and not any("temp" in b for b in run)


def test_first_person_narrative_reads_as_steps():
    rec = record("We then moved the clear top phase into another tube.\nWe centrifuged the tube at 400 g for 6 min.\n")
    actions = _actions(rec)
    assert "transfer_liquid" in actions and "set_centrifuge" in actions, actions


def test_a_pellet_dissolved_at_a_temperature_holds_there_and_the_earlier_hold_does_not():
    rec = record("1. Air-dry the pellet for 4 min and dissolve it in 25 µL of water at 50 °C for 8 min.\n")
    waits = [b for _e, b in _values(rec) if b.get("type") == "wait_time"]
    assert {"type": "wait_time", "time": "4min"} in waits
    assert {"type": "wait_time", "time": "8min", "temp": "50℃"} in waits
    assert {"action": "aspirate", "object": "water", "amount": "25μL"} in [b for _e, b in _values(rec)]


def test_returning_a_tube_to_ice_is_a_move_and_a_hold():
    rec = record("1. Heat the tube in a 42 °C water bath for 40 seconds, then return the tube to ice for 3 min.\n")
    bodies = _bodies(rec)
    assert {"action": "pick_and_place", "object": "tube", "place": "ice"} in bodies
    assert {"type": "wait_time", "time": "3min"} in bodies


def test_plate_wash_words_removal_and_an_unset_device():
    rec = record("1. Remove the coating liquid by tipping the plate over a sink.\n"
                 "2. Wash each well 3 times with 250 µL of wash buffer; tap the plate dry after the final wash.\n"
                 "3. Add 80 µL of substrate per well and incubate 12 min in the dark.\n")
    bodies = _bodies(rec)
    actions = [b.get("action") for b in bodies]
    assert not any("by tipping" in str(b.get("observe", "")) for b in bodies)  # the liquid's name ends at "by"
    # a wash removes its liquid each time; "after the final wash" is no further wash
    assert actions.count("discard_medium") == 2 and actions.count("aspirate") == 1
    assert not any(b.get("action") == "set_device" for b in bodies)  # nothing the text states to set


def test_an_alternative_in_brackets_is_not_read_into_the_first():
    rec = record("1. Incubate at 4 °C overnight (or on ice for 20 minutes).\n")
    assert "20min" not in str(rec["program"])


def test_an_operation_stated_by_its_means_is_read_from_the_gerund():
    text = ("1. Precipitate the plasmid by slowly adding 3 ml cold isopropanol, then invert gently.\n"
            "2. Clear the column by spinning at 900 x g for 2 min.\n"
            "3. Stabilise the lysate by sonicating it on ice.\n")
    rec = record(text)
    bodies = _bodies(rec)
    assert {"action": "aspirate", "object": "cold isopropanol", "amount": "3mL"} in bodies
    assert {"action": "set_centrifuge", "force": "900g", "time": "2min"} in bodies
    # a duration of the means is the device's run, not a bench wait of its own
    assert {"type": "wait_time", "time": "2min"} not in bodies
    # no known verb behind the gerund: nothing is guessed, the sentence says so
    third = next(s for s in rec["sentences"] if text[s["span"][0]:s["span"][1]].startswith("3."))
    assert third["status"] == "unsupported" and not third["items"]


def test_gerunds_map_only_to_known_imperatives():
    from protoact.pipeline.rules.clauses import gerund_to_imperative, means_text

    assert [gerund_to_imperative(w) for w in ("adding", "placing", "spinning", "vortexing", "inverting")] == \
        ["add", "place", "spin", "vortex", "invert"]
    assert gerund_to_imperative("electroeluting") is None and gerund_to_imperative("thing") is None
    assert means_text("equilibrate the resin by gently rotating it for 5 min") == "rotate it for 5 min"
    assert means_text("equilibrate the resin for 5 min") is None


def test_a_measured_draw_of_a_named_liquid_is_one_transfer_of_it():
    rec = record("1. Take 400 uL of the lysate and put it into a 2 mL tube holding 600 uL of 40% glycerol.\n"
                 "2. Transfer 250 µl of the supernatant culture into a fresh tube.\n"
                 "3. Add 8 µL 4% paraformaldehyde and vortex.\n")
    bodies = _bodies(rec)
    assert {"action": "aspirate", "object": "lysate", "amount": "400μL"} in bodies
    assert {"action": "aspirate", "object": "40% glycerol", "amount": "600μL"} in bodies  # the tube's contents, first
    assert [b.get("place") for b in bodies if b.get("action") == "dispense"][:2] == ["2 mL tube", "2 mL tube"]
    # a reagent dispensed into a vial is added to it, never stored as cells
    assert {"action": "aspirate", "object": "4% paraformaldehyde", "amount": "8μL"} in bodies
    assert not any(b.get("action") == "cell_storage" for b in bodies)


def test_the_volume_after_the_verb_names_what_is_added_not_the_destinations_contents():
    rec = record("1. Add 3ml whole milk to a 50 ml tube containing 9 ml of lysis buffer.\n")
    bodies = _bodies(rec)
    assert {"action": "aspirate", "object": "whole milk", "amount": "3mL"} in bodies
    assert not any("lysis buffer" in str(b.get("object", "")) for b in bodies)


def test_repeat_names_the_steps_of_the_texts_own_numbering():
    text = ("1. Add 600 µL of wash solution to the column.\n2. Spin at 11000 x g for 1 min.\n"
            "3. Vortex the collection tube.\n4. Repeat steps 1-2 two more times.\n")
    rec = record(text)
    bodies = _bodies(rec)
    repeats = [b for b in bodies if b.get("action") == "repeat"]
    # back to the addition of step 1, not to the vortex of step 3; "two more times" is two repetitions
    assert repeats == [{"action": "repeat", "back": "aspirate", "count": "2"}]
    # unnumbered lines give a reference nothing to mean: no repeat is guessed, the sentence says so
    unnumbered = record("Add 600 µL of wash solution to the column.\nSpin at 11000 x g for 1 min.\n"
                        "Vortex the collection tube.\nRepeat steps 1-2 two more times.\n")
    assert not any(b.get("action") == "repeat" for _e, b in _values(unnumbered))
    assert unnumbered["sentences"][-1]["status"] == "not_understood"


def test_a_per_well_amount_names_its_reagent_and_set_up_moves_nothing():
    rec = record("1. Set up the digestion in a PCR tube on ice.\n2. Add 150μL/well of blocking buffer.\n"
                 "3. Halt the reaction by placing the tube on ice.\n")
    bodies = _bodies(rec)
    assert {"action": "add_reagent_to_plate", "reagent": "blocking buffer", "plate": "unnamed container", "volume": "150μL"} in bodies
    assert [b for b in bodies if b.get("action") == "pick_and_place"] == [{"action": "pick_and_place", "object": "tube", "place": "ice"}]


def test_a_conditional_step_is_recorded_not_run_unconditionally():
    text = ("1. If the column clogs, spin it again at 8000 x g for 2 min.\n"
            "2. Add 40 µL of elution buffer if the membrane looks dry.\n"
            "3. Spin at 8000 x g for 1 min (in the cold room if possible).\n")
    rec = record(text)
    bodies = _bodies(rec)
    assert [b for b in bodies if b.get("action") == "set_centrifuge"] == [{"action": "set_centrifuge", "force": "8000g", "time": "1min"}]
    assert not any(b.get("action") == "aspirate" for b in bodies)
    first, second = rec["sentences"][0], rec["sentences"][1]
    assert first["status"] == second["status"] == "not_understood"
    assert "conditional" in first["reason"] and "the column clogs" in first["reason"]
    assert any("conditional step" in w for w in rec["warnings"])


def test_a_bare_wait_and_a_combination_of_measured_liquids_are_read():
    rec = record("1. Wait 3 minutes.\n2. Combine 4 uL of 5X buffer with 2 uL of ligase and 14 uL water.\n"
                 "3. Mix 6 µL of oligo A and 6 µL of oligo B in a PCR tube.\n4. Apply 80 µL of blocking solution to the slide.\n")
    bodies = _bodies(rec)
    assert {"type": "wait_time", "time": "3min"} in bodies
    drawn = [(b["object"], b["amount"]) for b in bodies if b.get("action") == "aspirate"]
    assert drawn == [("5X buffer", "4μL"), ("ligase", "2μL"), ("water", "14μL"), ("oligo A", "6μL"), ("oligo B", "6μL"),
                     ("blocking solution", "80μL")]
    # every aspirate has its dispense: no liquid is left in the tip, no dispense of nothing
    assert [b.get("action") for b in bodies].count("dispense") == len(drawn)
    assert {"action": "dispense", "place": "PCR tube", "amount": "6μL"} in bodies


def test_an_amount_is_never_part_of_a_liquids_name():
    rec = record("1. Add an equal volume (70 µL) of 10% SDS and mix.\n2. Wash the pellet with 400µl cold 80% ethanol.\n")
    objects = [b["object"] for _e, b in _values(rec) if b.get("action") == "aspirate"]
    assert objects == ["10% SDS", "cold 80% ethanol"]


def test_a_trailing_setting_is_no_part_of_a_name_and_a_times_sign_counts():
    from protoact.pipeline.rules.lexicon import liquid_after

    rec = record("1. Add 2 mL of blocking buffer overnight at 4 °C.\n2. Rinse 4x with wash buffer.\n")
    bodies = _bodies(rec)
    assert [b["object"] for b in bodies if b.get("action") == "aspirate"] == ["blocking buffer", "wash buffer"]
    assert {"type": "wait_time", "time": "overnight", "temp": "4℃"} in bodies
    assert {"action": "repeat", "back": "aspirate", "count": "3"} in bodies
    assert liquid_after("10 mL of medium every 2 days", 9) == "medium"
    assert liquid_after("50 μl of warm 65°C buffer EB", 9).endswith("65°C buffer EB")  # before the noun: kept


def test_plating_a_measured_amount_and_growing_for_a_time_are_read():
    rec = record("1. Grow the transformed strain for 16 h at 37 °C with shaking at 220 rpm.\n"
                 "2. Plate 150 µl onto two selection plates.\n")
    bodies = _bodies(rec)
    # the text names no device: the run is kept on an unnamed one, with the settings it states
    assert {"action": "set_device", "device": "unnamed device", "temp": "37℃", "speed": "220r/min"} in bodies
    assert {"type": "wait_time", "time": "16h", "device": "unnamed device"} in bodies
    assert any(b.get("action") == "cell_seed" and b.get("volume") == "150μL" for b in bodies)


def test_a_spin_column_flow_through_is_discarded_and_the_column_placed_whole():
    rec = record("1. Spin the column at 12000 x g for 1 min and discard the flow-through.\n"
                 "2. Set the column into a fresh 1.5 ml tube.\n")
    bodies = _bodies(rec)
    assert [b.get("action") for b in bodies].count("discard_medium") == 1
    assert {"action": "pick_and_place", "object": "column", "place": "1.5 ml tube"} in bodies  # a decimal point ends no name


def test_passive_prose_chains_and_a_verb_applied_with_a_measured_liquid():
    rec = record("The lysate was extracted with 1 volume of chloroform and spun at 9000 × g for 8 min.\n"
                 "The pellet was rinsed with 80% ethanol, air-dried for 6 min and dissolved in 40 µL TE buffer.\n")
    bodies = _bodies(rec)
    actions = _kinds(bodies)
    assert {"action": "aspirate", "object": "chloroform", "amount": "1 volume"} in bodies
    assert {"action": "set_centrifuge", "force": "9000g", "time": "8min"} in bodies
    assert {"action": "aspirate", "object": "TE buffer", "amount": "40μL"} in bodies
    # the drying comes between the rinse and the dissolving, as the sentence orders them
    dry = bodies.index({"type": "wait_time", "time": "6min"})
    assert actions.index("discard_medium") < dry < bodies.index({"action": "aspirate", "object": "TE buffer", "amount": "40μL"})


def test_measured_liquids_named_like_mixtures_or_layers_are_pipetted_and_waste_alcohol_poured_off():
    rec = record("1. Add 1.5 ml of the top layer buffer to a 15 ml tube.\n2. Put 300 µl of lysis mixture into the tube.\n"
                 "3. Pour off the isopropanol.\n")
    bodies = _bodies(rec)
    assert [(b["object"], b["amount"]) for b in bodies if b.get("action") == "aspirate"] == \
        [("top layer buffer", "1.5mL"), ("lysis mixture", "300μL")]
    assert [b.get("action") for b in bodies].count("discard_medium") == 1


def test_a_purpose_infinitive_is_not_run_as_an_operation():
    rec = record("1. Air the pellet in a desiccator to remove the ethanol.\n"
                 "2. Add 600 µl of 70% ethanol to wash the pellet.\n"
                 "3. Spin at 800 x g for 3 min to pellet the nuclei.\n"
                 "4. Carefully pipette to remove the supernatant.\n")
    bodies = _bodies(rec)
    actions = _kinds(bodies)
    status = [s["status"] for s in rec["sentences"]]
    # 1: drying is no removal (a guessed aspiration would take the pellet): not read, with a reason
    assert status[0] != "mapped" and "discard_medium" not in actions[:actions.index("aspirate")]
    # 2: the purpose "to wash" adds no removal of its own; the ethanol is added
    assert {"action": "aspirate", "object": "70% ethanol", "amount": "600μL"} in bodies
    # 3: the spin is run, nothing is "pelleted" twice
    assert {"action": "set_centrifuge", "force": "800g", "time": "3min"} in bodies
    # 4: a verb with no object of its own is done the way the infinitive says
    assert actions[-1] == "discard_supernatant"
    # "to discard" says what becomes of what is poured: nothing is kept
    poured = _kinds(_bodies(record("Pour out the supernatant to discard.")))
    assert "discard_supernatant" in poured and "transfer_liquid" not in poured


def test_existing_aliquots_are_not_aliquoted_again_and_a_portion_is_its_liquid():
    rec = record("1. Rock the aliquots gently for 20 min.\n2. Add 50-80 µL aliquots of peroxide to the vial.\n"
                 "3. Pipette 100 µl aliquots of the cells into chilled tubes.\n")
    bodies = _bodies(rec)
    assert {"action": "shake", "object": "unnamed container", "time": "20min"} in bodies
    assert {"action": "aspirate", "object": "peroxide", "amount": "50-80μL"} in bodies
    assert [b["action"] for b in bodies if b.get("action") in ("cell_storage", "transfer_liquid")] == ["transfer_liquid"]
    assert not any(b.get("action") == "cell_storage" for b in bodies)


def test_a_liquid_added_to_a_measured_amount_of_another_measures_that_first():
    rec = record("1. Add 3 µL of the probe stock to 150 µL of hybridisation buffer and vortex.\n"
                 "2. Add 4 µl of the ligation into 30 µl competent cells.\n"
                 "3. Add 8 µL of loading dye to 40 µL of each sample.\n")
    draws = [(b["object"], b["amount"]) for b in _bodies(rec) if b.get("action") == "aspirate"]
    # the destination's stated amount goes in first; a portion of something already there ("of each sample")
    # is not measured out again
    assert draws == [("hybridisation buffer", "150μL"), ("probe stock", "3μL"), ("competent cells", "30μL"),
                     ("ligation", "4μL"), ("loading dye", "8μL")]


def test_a_wash_stated_by_its_means_runs_each_coordinated_part():
    rec = record("1. Wash the concentrator tubes by adding 400 µl of buffer W and centrifuging for 45 s.\n"
                 "2. Wash the cells by adding cold buffer up to 5 mL; spin at 300 x g for 4 minutes.\n")
    bodies = _bodies(rec)
    # step 1: the buffer goes into the tubes the wash acts on, then the stated spin runs once (and step 2's once)
    first_dispense = next(b for b in bodies if b.get("action") == "dispense")
    assert first_dispense == {"action": "dispense", "place": "concentrator tubes", "amount": "400μL"}
    spins = [b.get("time") for b in bodies if b.get("type") == "wait_time" or b.get("action") == "set_centrifuge"]
    assert spins == ["45s", "4min", "4min"] and "discard_medium" not in _kinds(bodies)
    # step 2: "up to 5 mL" ends the liquid's name
    assert [b["object"] for b in bodies if b.get("action") == "aspirate"] == ["buffer W", "cold buffer"]


def test_a_value_after_then_or_another_verb_is_not_given_to_the_operation_before_it():
    rec = record("1. Heat shock at 42 °C, 40 s, then straight back on ice 3 min.\n"
                 "2. Add 2 µl of antibody to 300 µl of buffer, mix, and apply 100 µl per slide for 1 h.\n"
                 "3. Centrifuge, then incubate 5 min.\n")
    bodies = _bodies(rec)
    # the heated run lasts 40 s; the 3 min on ice are no setting of it
    heated = [b for b in bodies if b.get("device") == "unnamed device" and ("temp" in b or "time" in b)]
    assert heated[:2] == [{"action": "set_device", "device": "unnamed device", "temp": "42℃"},
                          {"type": "wait_time", "time": "40s", "device": "unnamed device"}]
    assert not any(b.get("time") == "3min" for b in bodies if b.get("device"))
    assert {"type": "wait_time", "time": "3min", "temp": "on ice"} in bodies  # the hold on ice after it
    # the mixing is not timed by the application's hour
    assert [b for b in bodies if b.get("action") == "shake"] == [{"action": "shake", "object": "unnamed container"}]
    # the planner's 5 min default for an untimed spin is no reading of the incubation's 5 min
    assert {"type": "wait_time", "time": "5min", "device": "centrifuge"} not in bodies


def test_an_ampersand_joins_clauses_and_a_humid_chamber_counts_nothing():
    rec = record("1. Add 900 ul SOC & shake 1 h at 220 rpm.\n"
                 "2. Dilute the antibody 1:500 in buffer; incubate overnight at 4 °C in a humid chamber.\n")
    kinds = _kinds(_bodies(rec))
    assert {"action": "shake", "object": "unnamed container", "time": "1h", "speed": "220r/min"} in _bodies(rec)
    assert "count_cells_trypan_blue" not in kinds


def test_a_table_typed_without_its_separator_row_reads_one_step_per_row():
    rec = record("Step | Action | Volume | Notes\n1 | Dispense wash buffer into all wells | 80 µL | multichannel\n"
                 "2 | Add the test compounds to columns 1-6 | 15 µL | the rest are controls\n3 | Shake plate | - | 20 s, 500 rpm\n")
    rows = {s["span"][0]: s for s in rec["sentences"]}
    assert len(rows) == 4 and [s["status"] for s in rows.values()][0] == "not_procedural"
    bodies = _bodies(rec)
    # each row's volume is its own liquid's ("wash buffer" was given 15 µL when the rows ran together)
    assert {"action": "add_reagent_to_plate", "reagent": "wash buffer", "plate": "unnamed container", "volume": "80μL"} in bodies
    assert {"action": "aspirate", "object": "test compounds", "amount": "15μL"} in bodies
    assert {"action": "shake", "object": "plate", "time": "20s", "speed": "500r/min"} in bodies
    # every item is traced to its own row only
    assert all(len(s["items"]) <= 3 for s in rec["sentences"])


def test_a_phase_removed_to_a_fresh_tube_is_kept_and_an_aside_inside_a_name_is_skipped():
    bodies = _bodies(record("1. 400 µl of pre-warmed (60 °C) lysis buffer was added to the tube.\n"
                            "2. The upper phase was carefully removed to a fresh tube.\n"))
    assert {"action": "aspirate", "object": "lysis buffer", "amount": "400μL"} in bodies
    kinds = _kinds(bodies)
    assert "transfer_liquid" in kinds and "discard_medium" not in kinds


def test_amounts_restated_in_brackets_pair_with_their_own_liquids():
    bodies = _bodies(record("1. Add 0.1 volumes (12 uL) of 3 M sodium acetate and 0.8 volumes (96 uL) of isopropanol.\n"
                            "2. Add 1/10 volume of buffer R (~6 µl) and 3 µl of nuclease, mix gently.\n"))
    draws = [(b["object"], b["amount"]) for b in bodies if b.get("action") == "aspirate"]
    assert draws == [("3 M sodium acetate", "12μL"), ("isopropanol", "96μL"), ("buffer R", "6μL"), ("nuclease", "3μL")]


def test_lab_book_shorthand_names_liquids_and_seeding_into_medium_measures_the_medium():
    rec = record("• Rinse once w/ 4 mls DPBS.\n• 3 ml trypsin on, rock to cover.\n"
                 "• Add 7 ml media, pipette up & down to break clumps.\n• Seed 1 x 10^6 cells into a new flask with 12 ml media.\n")
    bodies = _bodies(rec)
    draws = [(b["object"], b["amount"]) for b in bodies if b.get("action") == "aspirate"]
    assert draws == [("DPBS", "4mL"), ("trypsin", "3mL"), ("media", "7mL"), ("media", "12mL")]
    assert "resuspension" in _kinds(bodies)
    # the 12 mL is the flask's medium; how much suspension is seeded the text does not say
    seeded = next(b for b in bodies if b.get("action") == "cell_seed")
    assert seeded["volume"] == "appropriate volume"


def test_a_measured_transfer_into_wells_of_a_plate_is_pipetted_there():
    bodies = _bodies(record("1. Transfer 35 µL of nuclease-free water from the trough to wells A1-H1 of the assay plate.\n"
                            "2. Transfer 5 µL of each RNA sample from the source plate to the matching well of the assay plate.\n"))
    assert [(b["action"], b.get("object") or b.get("place"), b["amount"]) for b in bodies if "amount" in b] == [
        ("aspirate", "nuclease-free water", "35μL"), ("dispense", "assay plate", "35μL"),
        ("aspirate", "RNA sample", "5μL"), ("dispense", "assay plate", "5μL")]
    assert "transfer" not in _kinds(bodies)  # a measured sample is a liquid, not an object moved whole


def test_section_numbered_steps_are_steps_and_an_amount_opening_a_line_is_no_number():
    rec = record("Column clean-up\n4.1 Add 300 µl of binding buffer to the sample and mix by pipetting.\n"
                 "4.2 Spin 45 sec at 9,000 x g. Discard the flow-through.\n4.2.1 Wash with 400 µl wash buffer.\n"
                 "2.5 mL of elution buffer was added to the column.\n")
    status = [s["status"] for s in rec["sentences"]]
    assert status[0] == "not_procedural" and status[1:] == ["mapped"] * (len(status) - 1)
    bodies = _bodies(rec)
    assert [(b["object"], b["amount"]) for b in bodies if b.get("action") == "aspirate"] == [
        ("binding buffer", "300μL"), ("wash buffer", "400μL"), ("elution buffer", "2.5mL")]
    assert {"action": "set_centrifuge", "force": "9000g", "time": "45s"} in bodies


@pytest.mark.parametrize("text, kind", [
    ("1. Add 20 µl of Cell Count Beads to each tube.", "count_cells_trypan_blue"),
    ("1. Pipette 10 µl mounting medium onto a microscope slide.", "microscopic_observe"),
    ("1. Add 100 µl of substrate to each well of the microplate.", "measure_cell_viability"),
    ("1. Pipette 50 µl of buffer onto the shaker platform tray.", "put_into_device"),
])
def test_a_noun_does_not_start_an_operation_where_a_handling_verb_opens_the_clause(text, kind):
    kinds = _kinds(_bodies(record(text)))
    assert kind not in kinds
    assert {"aspirate", "add_reagent_to_plate"} & set(kinds)  # the verb's own operation is what is done


def test_a_noun_in_an_aside_starts_nothing_and_a_centrifuge_bottle_is_a_container():
    kinds = _kinds(_bodies(record("1. Mix the resin by stirring for 10 min (Acme Microscopy Supplies).")))
    assert "microscopic_observe" not in kinds and "shake" in kinds
    bodies = _bodies(record("1. Transfer the supernatant to a 250 mL centrifuge bottle."))
    assert _kinds(bodies) == ["resource_ready", "transfer_liquid"]
    assert bodies[1]["target"] == "250 mL centrifuge bottle"
    # a clause opened by the verb still spins the bottles
    spun = _bodies(record("1. Centrifuge bottles at 1500 x g for 15 min."))
    assert {"action": "set_centrifuge", "force": "1500g", "time": "15min"} in spun


def test_a_stand_after_and_let_is_a_clause_of_its_own():
    kinds = _kinds(_bodies(record("1. Vortex the tube briefly and let it stand 2 min.")))
    assert kinds == ["shake", "wait_time"]


def test_a_wash_that_names_no_liquid_gets_no_liquid_of_another_step():
    text = "1. Add 1 ml PBS to the tube.\n2. Spin down and wash the pellet.\n3. Wash the pellet again.\n"
    draws = [b["object"] for b in _bodies(record(text)) if b.get("action") == "aspirate"]
    # step 2 names no liquid (not PBS); step 3 refers back to the wash before it
    assert draws == ["PBS", "unnamed liquid", "PBS"]
    # BioP2E's conventions keep their reading: the last liquid used
    draws = [b["object"] for b in _bodies(record(text, "biop2e")) if b.get("action") == "aspirate"]
    assert draws == ["PBS", "PBS", "PBS"]


def test_a_numbered_label_before_the_instruction_is_no_wash():
    text = ("1. Wash #1: Add 200 µl of 70% ethanol to the beads.\n2. Wash #1: Leave the beads 45 seconds on the bench.\n"
            "3. Wash #1: Remove and discard the supernatant.\n")
    kinds = _kinds(_bodies(record(text)))
    assert kinds.count("aspirate") == 1 and kinds.count("discard_medium") + kinds.count("discard_supernatant") == 1


def test_a_removal_then_replacement_removes_once_and_the_new_amount_is_the_addition():
    bodies = _bodies(record("1. Remove the ethanol and replace with new 500ul ethanol."))
    assert [(b["action"], b.get("amount") or b.get("volume")) for b in bodies if "action" in b] == [
        ("discard_medium", None), ("aspirate", "500μL"), ("dispense", "500μL")]
    kinds = _kinds(_bodies(record("1. Remove the medium and replace with 2 ml fresh medium.")))
    assert kinds.count("discard_medium") == 1


def test_a_weighed_solid_in_words_is_not_pipetted_and_a_clause_verb_is_not_part_of_a_name():
    rec = record("1. Add 0.5 grams NaCl and stir for 10 minutes.")
    assert "aspirate" not in _kinds(_bodies(rec))
    assert "weighed out" in " ".join(s.get("reason", "") for s in rec["sentences"])
    bodies = _bodies(record("1. Swirl flask for 2 minutes on the bench."))
    assert bodies == [{"action": "shake", "object": "flask", "time": "2min"}]


def test_an_unsupported_operation_is_named_by_its_verb_not_by_a_sequence_word():
    rec = record("1. Then pour the crystals into a weigh boat.")
    assert [s["status"] for s in rec["sentences"]] == ["unsupported"]
    assert "'pour'" in rec["sentences"][0]["reason"]
    assert "'apply'" in record("1. Apply a filter over the support.")["sentences"][0]["reason"]


def test_a_spin_column_is_a_container_spun_as_it_is_and_liquids_go_onto_it():
    text = ("1. Apply 700 µl of the lysate to the spin column. Centrifuge 1 min and discard the flow-through.\n"
            "2. Wash the column with 500 µl wash buffer and centrifuge for 1 min.\n"
            "3. Place the column in a clean 1.5 ml tube and add 30 µl of water to the column.\n")
    bodies = _bodies(record(text))
    places = {b.get("place") or b.get("target") for b in bodies if b.get("action") in ("dispense", "transfer_liquid")}
    assert places == {"spin column"}  # "the column" is the spin column; never the tube the lysate came from
    spun = [b["object"] for b in bodies if b.get("action") == "put_into_centrifuge"]
    assert spun == ["spin column", "spin column"]  # no move into a centrifuge tube the text never names


def test_a_materials_line_is_a_list_and_a_drop_on_a_microscope_slide_is_no_observation():
    rec = record("Materials: lysis buffer, wash buffer, elution buffer\n1. Add 200 µl lysis buffer to the cells.\n")
    assert rec["sentences"][0]["status"] == "not_procedural"
    assert _kinds(_bodies(rec)) == ["resource_ready", "aspirate", "dispense"]
    bodies = _bodies(record("1. Place 10 µl of the suspension on a microscope slide."))
    assert "microscopic_observe" not in _kinds(bodies)
    assert {"action": "dispense", "place": "microscope slide", "amount": "10μL"} in bodies


def test_prose_whose_number_words_end_no_sentence_keeps_each_value_in_its_own_sentence():
    # normalised, "Two millilitres ... One millilitre aliquots" reads as fewer sentences than the text has;
    # each sentence's values must still stay with that sentence's items
    text = ("The medium was removed and the cells were rinsed with 4 ml of PBS. Two millilitres of trypsin were added. "
            "The cells were spun at 300 x g for 4 minutes. The supernatant was removed and the pellet was taken up in "
            "6 ml of freezing medium. One millilitre aliquots were dispensed into cryovials and frozen at -80 °C.\n")
    rec = _rec(text)
    bodies = _bodies(rec)
    spin = next(b for b in bodies if b.get("action") == "set_centrifuge")
    assert spin == {"action": "set_centrifuge", "force": "300g", "time": "4min"}  # no -80 °C from a later sentence
    removals = [b for b in bodies if b.get("action") in ("discard_medium", "discard_supernatant")]
    assert removals and all("volume" not in b for b in removals)  # 2 mL and 6 mL are additions, not removals
    assert len([s for s in rec["sentences"] if s["status"] == "mapped"]) == 5


def test_bench_bullets_hold_on_ice_add_by_plus_and_a_range_volume_is_no_part_of_the_name():
    text = ("- add 2-4 ul of the ligation to the cells, flick 3x\n- ice 20 min\n- heat 42C, 45 sec\n"
            "- back on ice 5 min\n- + 300 ul SOC\n")
    rec = record(text)
    assert [s["status"] for s in rec["sentences"]] == ["mapped"] * 5
    bodies = _bodies(rec)
    assert {"action": "aspirate", "object": "ligation", "amount": "2-4μL"} in bodies
    assert {"action": "aspirate", "object": "SOC", "amount": "300μL"} in bodies
    waits = [b["time"] for b in bodies if b.get("type") == "wait_time"]
    assert "20min" in waits and "5min" in waits


def test_repeat_step_and_repeat_once_ask_for_one_more_pass_and_a_per_well_volume_keeps_its_liquid():
    rec = _rec("1. Wash the plate with 300 µl wash buffer.\n2. Repeat step 1.\n3. Add 200 µl/well blocking buffer.\n"
               "4. Rinse with PBS.\n5. Repeat once.\n")
    bodies = _bodies(rec)
    assert [b["count"] for b in bodies if b.get("action") == "repeat"] == ["1", "1"]
    assert {"action": "add_reagent_to_plate", "reagent": "blocking buffer", "plate": "plate", "volume": "200μL"} in bodies
    # "repeat if necessary" is a branch, not a pass
    kinds = _kinds(_bodies(record("1. Rinse with PBS.\n2. Repeat if necessary.\n")))
    assert "repeat" not in kinds


def test_a_volume_containing_an_amount_draws_the_liquid_named_after_it():
    bodies = _bodies(record("1. Add 2-4 µl containing 5-50 ng of the plasmid to the thawed cells."))
    assert {"action": "aspirate", "object": "plasmid", "amount": "2-4μL"} in bodies


def test_a_name_is_the_texts_only_where_its_words_qualify_that_noun_there():
    # "centrifuge" (the verb) and, elsewhere, "tube" do not name a "centrifuge tube"
    bodies = _bodies(record("1. Centrifuge the cells for 5 min at 300 x g.\n2. Transfer the supernatant to a new tube.\n"))
    assert [b["object"] for b in bodies if b.get("action") == "put_into_centrifuge"] == ["unnamed container"]
    assert [b["target"] for b in bodies if b.get("action") == "transfer_liquid"] == ["new tube"]
    # the supernatant of a named tube keeps both names
    bodies = _bodies(record("1. Spin the 1.5 ml tube for 1 min at 10,000 x g.\n2. Transfer the supernatant to a clean tube.\n"))
    moved = next(b for b in bodies if b.get("action") == "transfer_liquid")
    assert (moved["source"], moved["target"]) == ("supernatant in 1.5 ml tube", "clean tube")
    # "centrifuge the tube" names a tube, not a "centrifuge tube"
    spun = _bodies(record("1. Centrifuge the tube for 1 min at 1000 x g."))
    assert [b["object"] for b in spun if b.get("action") == "put_into_centrifuge"] == ["tube"]


def _added(bodies):
    """(liquid, amount, vessel) of each aspirate + dispense pair, in order."""
    out = []
    for a, d in pairwise(bodies):
        if a.get("action") == "aspirate" and d.get("action") == "dispense":
            out.append((a["object"], a["amount"], d["place"]))
    return out


def test_each_entry_of_a_component_list_is_an_addition_into_the_leads_vessel():
    # entries after the colon, separated by semicolons, amount first
    rec = record("1. Per sample, combine the following in a PCR tube: 8 µL template DNA; 4 µL primer mix; 1 µL polymerase.")
    assert _added(_bodies(rec)) == [("template DNA", "8μL", "PCR tube"), ("primer mix", "4μL", "PCR tube"),
                                    ("polymerase", "1μL", "PCR tube")]
    # entries on bullet lines below the lead, name first, a total in brackets; every line is mapped
    rec = record("Mix the following components in a sterile tube (total volume 30 µl):\n- reaction buffer 3 µl\n"
                 "- enzyme mix 2 µl\n- DNA 25 µl\nVortex briefly.\n")
    assert _added(_bodies(rec)) == [("reaction buffer", "3μL", "sterile tube"), ("enzyme mix", "2μL", "sterile tube"),
                                    ("DNA", "25μL", "sterile tube")]
    assert [s["status"] for s in rec["sentences"]] == ["mapped"] * 5
    # a lead naming the mixture it sets up; names that open with a strength
    ligation = record("Set up the ligation:\n- 6 µl vector DNA\n- 2 µl 5x ligase buffer\n- 2 µl 70% glycerol\n")
    assert _added(_bodies(ligation)) == [("vector DNA", "6μL", "unnamed container"), ("5x ligase buffer", "2μL", "unnamed container"),
                                    ("70% glycerol", "2μL", "unnamed container")]
    # each entry's trace points at its own line and at the lead, which names the vessel
    entry = next(e for e, b in _values(rec) if b.get("object") == "enzyme mix")
    text = "Mix the following components in a sterile tube (total volume 30 µl):\n- reaction buffer 3 µl\n- enzyme mix 2 µl\n"
    assert {tuple(s) for s in entry["source"]} >= {(0, text.index("\n")), (text.index("- enzyme"), len(text) - 1)}


def test_a_component_list_whose_lead_opens_with_its_unit_or_whose_names_open_with_a_number_keeps_every_entry():
    # "For each reaction" before the verb; a name opening with a strand end or a locant ("5'", "2-")
    rec = record("1. For each reaction, mix the following in a PCR plate:9 µL 5' capped RNA (in water); "
                 "4 µL 2-mercaptoethanol buffer.")
    assert _added(_bodies(rec)) == [("5' capped RNA", "9μL", "PCR plate"), ("2-mercaptoethanol buffer", "4μL", "PCR plate")]
    assert rec["sentences"][0]["status"] == "mapped"


def test_a_component_list_the_text_leaves_open_names_no_vessel_and_a_missing_list_is_not_understood():
    # "in a tube or plate": the vessel is left to the user, so none is named
    bodies = _bodies(record("Combine the following in a tube or plate: 5 µL sample; 5 µL loading dye."))
    assert _added(bodies) == [("sample", "5μL", "unnamed container"), ("loading dye", "5μL", "unnamed container")]
    # the list the lead announces is not in the text (a table left out): nothing of "the following" is added
    rec = record("1. Add the following to each tube:\n2. Incubate at 37 °C for 1 h.\n")
    assert "following" not in str(rec["program"])
    assert rec["sentences"][0]["status"] == "not_understood"
    assert "not listed" in rec["sentences"][0]["reason"]
    # an instruction after the lead is no entry: it is read as itself
    rec = record("1. Add the following:\n2. Add 2 µL of enzyme.\n")
    assert _added(_bodies(rec)) == [("enzyme", "2μL", "unnamed container")]


def test_what_may_be_done_is_not_procedural_but_a_step_with_such_an_aside_is_run():
    rec = record("1. Samples can be kept at -20 °C for a month.\n2. Incubate at 37 °C for 2 h (incubation can be extended).\n"
                 "3. Pour off the buffer through a mesh cap that can be fitted onto the tube.\n"
                 "4. Thawed enzyme stocks may be kept in the fridge for up to five weeks.\n")
    assert [s["status"] for s in rec["sentences"]] == ["not_procedural", "mapped", "mapped", "not_procedural"]
    assert "-20" not in str(rec["program"]) and "35d" not in str(rec["program"])  # no five-week wait


def test_a_supernatant_removed_to_a_vessel_is_kept_there():
    bodies = _bodies(record("1. Remove 40 µl of clear supernatant into a fresh 1.5 ml tube."))
    assert "discard_supernatant" not in _kinds(bodies)
    moved = next(b for b in bodies if b.get("action") == "transfer_liquid")
    assert (moved["target"], moved["volume"]) == ("1.5 ml tube", "40μL")
    # into waste it is discarded
    assert "discard_supernatant" in _kinds(_bodies(record("1. Remove the supernatant into the waste beaker.")))


def test_a_dilution_adds_the_diluents_amount_and_dilute_before_a_name_is_an_adjective():
    assert _added(_bodies(record("1. Dilute 2 ml of the lysate with 6 ml of PBS."))) == [("PBS", "6mL", "unnamed container")]
    assert _added(_bodies(record("1. Dilute the dye 1:20 using 3 µl in 57 µl water."))) == [("water", "57μL", "unnamed container")]
    bodies = _bodies(record("1. Add 30 µl dilute HCl."))
    assert "cell_dilution" not in _kinds(bodies) and _added(bodies) == [("dilute HCl", "30μL", "unnamed container")]


def test_a_stated_total_is_no_addition_and_restated_volumes_keep_their_own_liquids():
    assert _added(_bodies(record("1. Combine 6 µL of buffer with 3 µL of enzyme and 21 µL water for a total of 30 µL."))) == [
        ("buffer", "6μL", "unnamed container"), ("enzyme", "3μL", "unnamed container"), ("water", "21μL", "unnamed container")]
    assert _added(_bodies(record("1. Add 3 ml PBS and 7 ml of medium (10 ml in total)."))) == [
        ("PBS", "3mL", "unnamed container"), ("medium", "7mL", "unnamed container")]
    assert _added(_bodies(record("1. Add 0.1 volumes (5 µL) of buffer and 2 volumes (100 µL) of ethanol."))) == [
        ("buffer", "5μL", "unnamed container"), ("ethanol", "100μL", "unnamed container")]


def test_a_participle_with_its_own_setting_is_no_part_of_a_liquid_name():
    assert _added(_bodies(record("1. Add 400 µL 80% ethanol kept at -20 °C to the pellet."))) [0][:2] == ("80% ethanol", "400μL")


def test_a_repeat_on_a_schedule_states_no_count_and_is_not_run_once():
    rec = record("1. Wash with PBS.\n2. Repeat the sampling at 10 min intervals for 2 h.\n")
    assert "repeat" not in _kinds(_bodies(rec))
    assert rec["sentences"][1]["status"] == "not_understood"


def test_a_thing_taken_out_of_cold_storage_is_neither_discarded_nor_stored_again():
    for text in ("1. Remove the antifade and stain solutions from the -20 °C freezer.",
                 "1. Take the enzyme mixes out of the fridge."):
        rec = record(text)
        kinds = _kinds(_bodies(rec))
        assert not {"discard_medium", "discard_supernatant", "set_device", "put_into_device"} & set(kinds), (text, kinds)
        assert rec["sentences"][0]["status"] == "not_understood"
    # a medium removed from a flask is still discarded
    assert "discard_medium" in _kinds(_bodies(record("1. Remove the medium from the flask.")))


def test_of_equal_amounts_in_a_sentence_each_item_traces_the_one_written_beside_it():
    text = "1. Add 20 µl of buffer C and 20 µl of buffer D to the tube.\n2. Wait 2 min, then spin for 2 min at 9,000 x g.\n"
    rec = record(text)
    spans = {}
    for entry, body in _values(rec):
        if body.get("action") in ("aspirate", "dispense"):
            spans.setdefault(body.get("object") or "dispense", []).append(tuple(entry["values"]["amount"]["span"]))
    second = text.index("20 µl of buffer D")
    assert spans["buffer C"] == [(text.index("20 µl"), text.index("20 µl") + 5)]
    assert spans["buffer D"] == [(second, second + 5)]
    assert spans["dispense"] == [spans["buffer C"][0], spans["buffer D"][0]]  # each dispense gives what its aspirate drew
    entry, _ = next((e, b) for e, b in _values(rec) if b.get("action") == "set_centrifuge")
    assert entry["values"]["time"]["span"][0] == text.index("2 min at")
    # and the name's origin is where the whole name is written, not the "buffer" of "buffer C"
    entry, _ = next((e, b) for e, b in _values(rec) if b.get("object") == "buffer D")
    assert entry["values"]["object"]["span"][0] == text.index("buffer D")


def test_a_measured_portion_of_supernatant_mixed_with_a_liquid_is_kept_not_discarded():
    rec = record("1. Take off 15 µl of the supernatant and mix it with 15 µl of loading dye.")
    assert not {"discard_supernatant", "aspirate", "dispense"} & set(_kinds(_bodies(rec)))
    assert rec["sentences"][0]["status"] == "not_understood" and "not discarded" in rec["sentences"][0]["reason"]
    # a measured removal that leaves the pellet is still a discard
    assert "discard_supernatant" in _kinds(_bodies(record("1. Remove 900 µl of the supernatant, leaving the pellet.")))


def test_the_american_spelling_pipet_is_the_verb_and_a_pipet_tip_keeps_its_name():
    assert _added(_bodies(record("1. Pipet 35 µl of wash buffer into the tube."))) == [("wash buffer", "35μL", "tube")]
    assert _added(_bodies(record("1. Carefully pipet 12 µl of stain onto the glass slide."))) == [("stain", "12μL", "glass slide")]
    bodies = _bodies(record("1. Place the pipet tip box on the bench."))
    assert "pipette" not in str(bodies)


def test_suspend_is_the_verb_resuspend_and_suspended_cells_stay_a_name():
    bodies = _bodies(record("1. Suspend the cells in 7 ml of growth medium."))
    assert _added(bodies) == [("growth medium", "7mL", "unnamed container")]
    assert "resuspension" in _kinds(bodies)
    assert "resuspension" not in _kinds(_bodies(record("1. Keep the suspended cells on ice for 3 min.")))


def test_a_footnote_mark_is_no_part_of_a_volume_or_a_name():
    bodies = _bodies(record("1. Add 65 µl* of elution buffer to the column.\n*Use 90 µl for large preparations."))
    assert _added(bodies)[0] == ("elution buffer", "65μL", "column")
    assert "*" not in str(bodies)

def test_a_bracket_that_qualifies_a_listed_liquid_keeps_the_whole_list():
    bodies = _bodies(record("1. Combine 4 µL of ligase buffer with 2 µL of ligase (400 U/µL) and 14 µL of water."))
    assert _added(bodies) == [("ligase buffer", "4μL", "unnamed container"), ("ligase", "2μL", "unnamed container"),
                              ("water", "14μL", "unnamed container")]


@pytest.mark.parametrize("step", [
    "1. Add 3 µl of polymerase (Taq) and 40 µl of master mix (25 µl for half reactions) to the strip tube.",
    "1. Load 6 µL of the PCR product mixed with 1 µL of gel dye and 3 µL of water.",
    "1. Add 900 mL of water with 20 mL of Tris stock (pH 8) or 5 mL of salt solution.",
])
def test_several_measured_liquids_that_are_not_paired_add_none_and_say_why(step):
    rec = record(step)
    assert not {"aspirate", "dispense"} & set(_kinds(_bodies(rec)))  # never one liquid alone, the others dropped
    assert rec["sentences"][0]["status"] == "not_understood"
    assert "several measured liquids" in rec["sentences"][0]["reason"]


@pytest.mark.parametrize("step, expected", [
    ("1. Add 8 µl of stain per 8 ml of staining buffer.", ("stain", "8μL")),
    ("1. Add 2 uL of dye for a 2 mL final volume of cells.", ("dye", "2μL")),
    ("1. Transfer to a rinsed 25 ml volumetric flask filled with 15 ml of water.", ("water", "15mL")),
])
def test_a_ratio_a_total_or_a_vessel_size_is_no_second_liquid(step, expected):
    assert [(liquid, amount) for liquid, amount, _vessel in _added(_bodies(record(step)))] == [expected]

@pytest.mark.parametrize("sentence, status", [
    ("The lysate was sonicated on ice.", "unsupported"),  # an account of what was done: an operation
    ("A 1:3 split was made into new dishes.", "unsupported"),
    ("The plates were then scanned at 600 dpi.", "unsupported"),
    ("All reagents were purchased from a supplier.", "not_procedural"),  # where things came from
    ("The antibodies were obtained from the core facility.", "not_procedural"),
])
def test_an_operation_told_in_the_passive_is_never_passed_over_as_a_description(sentence, status):
    rec = record("Methods\n\n" + sentence)
    assert rec["sentences"][-1]["status"] == status

def test_a_sentence_never_ends_inside_a_bracket():
    rec = record("1. Wash the cells in staining buffer (Cat. No. 12345) and centrifuge for 4 min at 250 x g.")
    assert len(rec["sentences"]) == 1 and rec["sentences"][0]["status"] == "mapped"
    # a recipe's components in a bracket are one aside, not steps: nothing of it is added
    rec = record("1. Make the wash buffer (20 mL 100 mM NaCl; 150 µL 10% Tween 20).")
    assert "aspirate" not in _kinds(_bodies(rec))
    assert [r["status"] for r in rec["sentences"]] == ["unsupported"]


def test_a_line_that_opens_with_a_measured_liquid_adds_it():
    bodies = _bodies(record("- 3 ml Accutase, 37C 6 min\n- 9 ml medium"))
    assert [(liquid, amount) for liquid, amount, _ in _added(bodies)] == [("Accutase", "3mL"), ("medium", "9mL")]

@pytest.mark.parametrize("step", ["1. Rinse once with 4 ml of HBSS and aspirate.",
                                  "1. Wash with 4 ml of HBSS, then remove the HBSS."])
def test_the_removal_stated_beside_a_wash_is_the_washs_own(step):
    assert _kinds(_bodies(record(step))).count("discard_medium") == 1
    # a removal of something else is its own step
    assert _kinds(_bodies(record("1. Wash the cells with HBSS and remove the medium."))).count("discard_medium") == 2

@pytest.mark.parametrize("step, name", [("1. Add 6 ml of MEM + 5% FCS to the flask.", "MEM + 5% FCS"),
                                        ("- neutralise w/ 6 ml MEM+5% FCS", "MEM+5% FCS")])
def test_a_medium_written_with_a_plus_keeps_its_name_as_written(step, name):
    rec = _rec(step)
    body, spans = _one(_items(rec), "aspirate")
    assert body["object"] == name and spans["object"] in name  # named where the text writes it
    assert _one(_items(rec), "resource_ready")[0]["prepare"].startswith(name)

def test_two_additions_of_the_same_amount_take_their_own_words_and_the_new_dish_is_not_the_old_one():
    text = ("1. Once the cells have detached, stop the enzyme with six millilitres of medium, pipette gently to break up "
            "clumps and move one third of the suspension into a new 6 cm dish that already holds 6 ml of medium.")
    rec = _rec(text)
    items = _items(rec)
    added = [(b, sp) for b, sp in items if b.get("action") == "aspirate"]
    assert [b["amount"] for b, _ in added] == ["6mL", "6mL"]
    assert [sp["amount"] for _, sp in added] == ["six millilitres", "6 ml"]  # each its own words
    dispensed = [b["place"] for b, _ in items if b.get("action") == "dispense"]
    assert dispensed[0] != "new 6 cm dish" and dispensed[1] == "new 6 cm dish"  # the stopping medium stays in the old vessel
    transfer = _one(items, "transfer_liquid")[0]
    assert transfer["target"] == "new 6 cm dish" and "volume" not in transfer  # a third: no amount the text gives
    assert "resuspension" in _kinds(_bodies(rec))  # "pipette gently to break up clumps"


def test_a_thing_moved_into_a_filled_vessel_is_placed_there_after_the_liquid():
    bodies = _bodies(record("1. Transfer the coverslip, cells up, to a fresh 24-well plate containing 0.5 mL of blocking buffer."))
    assert _added(bodies) == [("blocking buffer", "0.5mL", "24-well plate")]
    assert {"action": "pick_and_place", "object": "coverslip", "place": "24-well plate"} in bodies
    assert "transfer_liquid" not in _kinds(bodies)


def test_a_culture_named_as_a_thing_runs_no_incubator_and_a_spin_column_is_no_spin():
    bodies = _bodies(record("1. To split the culture, leave the flask at 37 degrees for 4 minutes."))
    assert "incubator" not in str(bodies)
    for step in ("1. Recover the plasmid by miniprep, spin-column or precipitation.",
                 "1. Clean the DNA up by gel purification, spin-column or ethanol precipitation."):
        assert "put_into_centrifuge" not in _kinds(_bodies(record(step)))

def test_a_supernatant_applied_to_a_column_moves_onto_it_and_a_spin_column_title_is_no_step():
    rec = record("Spin-column cleanup (short version)\n\n1. Centrifuge 5 min at 12,000 x g.\n"
                 "2. Apply the supernatant (~600 µl) to the spin column.\n3. Apply pressure to the lid.")
    assert rec["sentences"][0]["status"] == "not_procedural"
    moved = [b for b in _bodies(rec) if b.get("action") == "transfer_liquid"]
    assert len(moved) == 1 and moved[0]["target"] == "spin column"
    assert rec["sentences"][-1]["status"] != "mapped"  # pressure applied to a lid moves no liquid

@pytest.mark.parametrize("step", ["1. Remove the supernatant, leaving about 80 µl above the pellet.",
                                  "1. Carefully pipette off the supernatant until about 0.5 mL is left."])
def test_a_removal_that_must_leave_an_amount_is_not_run_as_a_discard_of_all(step):
    rec = record(step)
    assert not {"discard_supernatant", "discard_medium"} & set(_kinds(_bodies(rec)))
    assert rec["sentences"][0]["status"] == "not_understood" and "amount left" in rec["sentences"][0]["reason"]


@pytest.mark.parametrize("step, kinds", [
    ("1. Carefully pipette off the supernatant.", ["discard_supernatant"]),
    ("1. Pipette 2 ml from the flask into a 15 ml tube.", ["transfer_liquid"]),
    ("1. Mix well with a sterile pipette.", ["resuspension"]),
    ("1. Gently pipette to be sure the cells are fully resuspended.", ["resuspension"]),
])
def test_pipetting_verbs(step, kinds):
    assert [k for k in _kinds(_bodies(record(step))) if k not in ("resource_ready", "visual_state")] == kinds


def test_an_amount_pipetted_from_a_vessel_into_another_is_a_transfer_of_its_content():
    moved = [b for b in _bodies(record("1. Pipette 2 ml from the flask into a 15 ml tube.")) if b.get("action") == "transfer_liquid"]
    assert moved == [{"action": "transfer_liquid", "source": "flask", "target": "15 ml tube", "volume": "2mL"}]

def test_a_process_allowed_to_run_for_a_stated_time_is_a_wait():
    bodies = _bodies(record("1. Allow the complexes to form for 12 minutes."))
    assert [(b["type"], b["time"]) for b in bodies if b.get("type") == "wait_time"] == [("wait_time", "12min")]
    assert not [b for b in bodies if "device" in b]  # on the bench: no device is run
    # at a stated temperature above the bench's, the wait runs on a device the text leaves unnamed
    bodies = _bodies(record("1. Allow the digestion to proceed for 25 min at 37 °C."))
    assert {"action": "set_device", "device": "unnamed device", "temp": "37℃"} in bodies
    assert _kinds(bodies)[0] == "put_into_device"
    # no time stated: nothing to wait for
    assert _kinds(_bodies(record("1. Allow the plate to cool."))) == []


def test_a_named_or_measured_liquid_moved_to_a_vessel_is_a_transfer_and_a_container_moved_is_not():
    bodies = _bodies(record("1. Transfer the eluate to a clean 1.5 ml tube."))
    assert [(b["action"], b["target"]) for b in bodies if b.get("action") == "transfer_liquid"] == [("transfer_liquid", "clean 1.5 ml tube")]
    bodies = _bodies(record("1. Transfer 2 mL to a conical tube."))
    assert [b.get("volume") for b in bodies if b.get("action") == "transfer_liquid"] == ["2mL"]
    for text in ("1. Transfer the spin column to a fresh collection tube.", "1. Transfer the lysate to a tube or a plate."):
        assert "transfer_liquid" not in _kinds(_bodies(record(text))), text


def test_a_sample_loaded_onto_a_column_is_moved_there_and_a_vessels_size_is_no_amount():
    bodies = _bodies(record("1. Load the lysate onto a spin column sitting in a 2 ml collection tube."))
    moved = [b for b in bodies if b.get("action") == "transfer_liquid"]
    assert [(b["target"], b.get("volume")) for b in moved] == [("spin column", None)]
    bodies = _bodies(record("1. Load 650 µl of the sample onto the spin column."))
    assert "650μL" in str(bodies)


def test_a_repeat_naming_washes_starts_at_the_wash_and_a_bare_range_names_steps():
    rec = record("1. Add 5 µl of stock to the tube.\n2. Vortex briefly.\n3. Add 200 µl of wash buffer to each well.\n"
                 "4. Tip off the wash buffer.\n5. Repeat twice more (three washes in all).\n")
    assert [b["back"] for b in _bodies(rec) if b.get("action") == "repeat"] == ["add_reagent_to_plate"]
    rec = record("1. Rinse with PBS.\n2. Spin 1 min at 500 x g.\n3. Repeat 1-2 twice more.\n")
    assert [(b["back"], b["count"]) for b in _bodies(rec) if b.get("action") == "repeat"] == [("aspirate", "2")]
    # unnumbered lines: the numbers name no step of the text, so nothing is repeated
    rec = record("Rinse with PBS.\nSpin 1 min at 500 x g.\nRepeat 1-2 twice more.\n")
    assert "repeat" not in _kinds(_bodies(rec))


def test_a_hold_in_a_measured_liquid_adds_it_and_cells_collected_in_a_liquid_are_taken_up_in_it():
    bodies = _bodies(record("1. Block the membrane in 8 ml of blocking buffer on a rocker for 45 min."))
    assert _added(bodies) == [("blocking buffer", "8mL", "unnamed container")]
    assert {"action": "start_device", "device": "rocker"} in bodies
    bodies = _bodies(record("1. Collect the cells in 6 ml of growth medium."))
    assert _added(bodies) == [("growth medium", "6mL", "unnamed container")]
    assert "transfer_liquid" not in _kinds(bodies)
    # a total volume names no liquid
    assert _added(_bodies(record("1. Incubate at 37 °C for 1 h in a 40 µl reaction volume."))) == []


def test_seeding_into_vessels_holding_medium_measures_the_medium_not_the_seeded_amount():
    bodies = _bodies(record("1. Seed the cells into three new flasks, each holding 11 ml of medium."))
    assert _added(bodies) == [("medium", "11mL", "three new flasks")]
    assert [b.get("volume") for b in bodies if b.get("action") == "cell_seed"] == ["appropriate volume"]
