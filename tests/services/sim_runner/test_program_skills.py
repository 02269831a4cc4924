"""Pipetting, shaking, the incubator door and `repeat` in action programs: real MuJoCo physics, every outcome read
from simulator state (the tip's position when the plunger moves, contacts, the object's pose)."""

from protoact_sim.program import Scene, execute_program, expand_repeats, plan_step, validate_program


def _prog(*subtasks):
    return {"stages": [{"monitor": [], "subtasks": list(subtasks)}]}


def test_liquid_steps_run_physically_and_move_volumes():
    rep = execute_program(_prog(
        {"action": "aspirate", "object": "PBS", "amount": "2mL"},
        {"action": "dispense", "place": "60 mm petri dish", "amount": "2mL"},
        {"action": "resuspension", "object": "60 mm petri dish"},
        {"action": "transfer_liquid", "source": "60 mm petri dish", "target": "15 mL tube"},
        {"action": "discard_supernatant", "object": "15 mL tube"},
    ), seed=1)
    steps = rep["steps"]
    assert [(s["mode"], s["status"]) for s in steps] == [("physical", "succeeded")] * 5, [s.get("detail") for s in steps]
    vols = [s["volumes_ml"] for s in steps]
    # the scene's starting volumes: tube 5 mL, second tube empty, dish 5 mL, reservoir 500 mL, waste empty
    assert vols[0] == {"tube": 5.0, "tube_b": 0.0, "dish": 5.0, "reservoir": 498.0, "waste": 0.0, "pipette": 2.0}
    assert vols[1]["dish"] == 7.0 and vols[1]["pipette"] == 0.0
    assert vols[2]["dish"] == 7.0 and vols[2]["pipette"] == 0.0  # up and down: nothing lost
    assert vols[3]["dish"] == 0.0 and vols[3]["tube"] == 12.0
    assert vols[4]["tube"] == 0.0 and vols[4]["waste"] == 12.0 and vols[4]["pipette"] == 0.0
    assert steps[0]["substitution"] == {"program": "PBS", "scene": "reagent reservoir"}
    assert [r["skill"] for r in steps[0]["results"]] == ["pipette_pick", "tip_into_reservoir", "aspirate"]
    # the pipette stays in the hand through a run of liquid steps and goes back after the last
    assert steps[1]["results"][0] == {"skill": "pipette_pick", "succeeded": True, "detail": "already held"}
    assert steps[4]["results"][-1] == {"skill": "pipette_return", "succeeded": True}
    resus = steps[2]["results"][-1]
    assert resus["skill"] == "resuspend" and resus["cycles"] == 3 and resus["ml_per_stroke"] == 3.5
    assert [r["skill"] for r in steps[4]["results"]] == ["pipette_pick", "tip_into_tube", "aspirate", "tip_into_waste",
                                                         "dispense", "pipette_return"]
    assert rep["physical"] == 5 and rep["physical_succeeded"] == 5


def test_shake_and_repeat():
    rep = execute_program(_prog(
        {"action": "take_out_incubator", "object": "60 mm petri dish"},
        {"action": "shake", "object": "60 mm petri dish"},
        {"action": "repeat", "back": "shake", "count": "1"},
        {"action": "shake", "object": "15 mL tube"},
    ), seed=0)
    steps = rep["steps"]
    assert [(s["action"], s["status"]) for s in steps] == [("take_out_incubator", "succeeded"), ("shake", "succeeded"),
                                                           ("shake", "succeeded"), ("shake", "succeeded")], \
        [s.get("detail") for s in steps]
    assert steps[2]["repeat"] == {"stage": 0, "index": 2, "pass": 1} and "repeat" not in steps[1]
    for s in steps[1:]:
        r = s["results"][0]
        assert r["held_throughout"] and r["set_down"] and r["travel_m"] >= 0.015
    assert steps[3]["results"][0]["skill"] == "shake_tube"
    assert (rep["total"], rep["program_steps"], rep["replayed_by_repeat"]) == (4, 4, 1)


def test_liquid_preconditions_and_unknown_containers_are_reported():
    rep = execute_program(_prog(
        {"action": "aspirate", "object": "15 mL tube", "amount": "20mL"},        # it holds 5 mL
        {"action": "dispense", "place": "60 mm petri dish", "amount": "1mL"},    # the pipette is empty
        {"action": "dispense", "place": "cell strainer", "amount": "1mL"},       # no such container
        {"action": "transfer_liquid", "source": "T75 flask", "target": "T25 flask"},
        {"action": "repeat", "back": "centrifuge_wash", "count": "1"},
    ), seed=2)
    steps = rep["steps"]
    assert [(s["mode"], s["status"]) for s in steps] == [("physical", "failed"), ("physical", "failed"),
                                                         ("unsupported", "unsupported"), ("unsupported", "unsupported"),
                                                         ("unsupported", "unsupported")]
    assert "holds 5 mL, less than the 20 mL" in steps[0]["detail"]
    assert "the pipette holds 0 mL" in steps[1]["detail"]
    assert steps[1]["results"][-1] == {"skill": "pipette_return", "succeeded": True}
    assert "no 'cell strainer'" in steps[2]["detail"]
    assert "both are played by the scene's one 60 mm petri dish" in steps[3]["detail"]
    assert "no earlier 'centrifuge_wash' step" in steps[4]["detail"]
    assert steps[1]["volumes_ml"]["tube"] == 5.0 and steps[1]["volumes_ml"]["dish"] == 5.0  # nothing moved


def test_the_tip_must_reach_the_container():
    scene = Scene(seed=3)
    try:
        scene.env.set_free("tube", [0.32, -0.02, 0.05])  # the tube stands on the bench, not in the rack
        for _ in range(10):
            scene.env.hold_step()
        assert scene.pip.pick()["succeeded"]
        r = scene.pip.tip_into("tube")
        assert r["succeeded"] is False and "not standing in its rack" in r["detail"]
        assert scene.pip.tip_container() is None
        r = scene.pip.plunger("tube", 1.0, draw=True)  # the tip is in no container
        assert r["succeeded"] is False and "not inside the 15 mL conical tube" in r["detail"]
        assert scene.pip.volumes["tube"] == 5.0 and scene.pip.held_ml == 0.0
        assert scene.pip.put_back()["succeeded"] and scene.pip.pipette_in_stand()
    finally:
        scene.close()


def test_other_containers_a_program_names_are_the_second_tube_or_substitutions():
    def where(text):
        sp = plan_step({"action": "dispense", "place": text, "amount": "1mL"})
        return sp.liquid[0][1], sp.substitution

    assert where("15 mL centrifuge tube") == ("tube", None)
    assert where("second 15 mL centrifuge tube") == ("tube_b", None)
    assert where("third 15 mL centrifuge tube") == ("tube_b", {"program": "third 15 mL centrifuge tube",
                                                               "scene": "second 15 mL conical tube"})
    for text in ("new T25 flask", "two 10 cm dishes"):
        assert where(text) == ("dish", {"program": text, "scene": "60 mm petri dish"})
    # a centrifuge step of another tube is still played by the one tube the rotor takes, reported
    sp = plan_step({"action": "put_into_centrifuge", "object": "second 15 mL tube"})
    assert sp.substitution == {"program": "second 15 mL tube", "scene": "15 mL conical tube"}
    items = validate_program(_prog({"action": "aspirate", "object": "PBS", "amount": "1mL"},
                                   {"action": "dispense", "place": "dish", "amount": "1mL"},
                                   {"action": "repeat", "back": "aspirate", "count": "2"}))
    assert [(sub["action"], rep and rep.get("pass")) for _, _, sub, rep in expand_repeats(items)] == [
        ("aspirate", None), ("dispense", None), ("aspirate", 1), ("dispense", 1), ("aspirate", 2), ("dispense", 2)]


def test_the_dish_comes_out_after_the_incubator_was_started():
    # pressing the incubator's button leaves the hand above the incubator; the arm parks in front
    # of the furniture so that the next skill's moves do not sweep through the incubator's top
    rep = execute_program(_prog({"action": "start_device", "device": "incubator"},
                                {"action": "take_out_incubator", "object": "60 mm petri dish"},
                                {"action": "transfer", "object": "60 mm petri dish", "target": "workspace"}), seed=4)
    assert [s["status"] for s in rep["steps"]] == ["succeeded"] * 3, [s.get("detail") for s in rep["steps"]]
    assert rep["steps"][2]["place"] == {"program": "workspace", "scene": "the bench"}
    assert rep["steps"][2]["results"][0]["detail"] == "the dish is already on the bench"


def test_incubator_steps_open_and_close_the_door():
    rep = execute_program(_prog({"action": "take_out_incubator", "object": "60 mm petri dish"},
                                {"action": "put_into_incubator", "object": "60 mm petri dish"}), seed=5)
    out, back = rep["steps"]
    assert out["status"] == "succeeded" and back["status"] == "succeeded", [s.get("detail") for s in rep["steps"]]
    # the scene starts with the door open; each step closes it after itself
    assert [r["skill"] for r in out["results"]] == ["dish_takeout", "door_close"]
    assert [r["skill"] for r in back["results"]] == ["door_open", "dish_place", "door_close"]
    assert back["results"][0]["door_m"] > 0.27 and back["results"][2]["door_m"] < 0.005


def test_a_closed_door_is_a_precondition():
    scene = Scene(seed=6)
    try:
        assert scene.run_skill("door_close")["succeeded"]
        assert scene.env.joint_q("door_slide") < 0.005
        r = scene.run_skill("dish_takeout")
        assert r["succeeded"] is False and "door is closed" in r["detail"]
        assert scene.pip.pick()["succeeded"]
        r = scene.pip.tip_into("dish")  # the dish is on the shelf behind the closed door
        assert r["succeeded"] is False and "door is closed" in r["detail"]
        r = scene.run_skill("door_open")
        assert r["succeeded"] is False and "holds the pipette" in r["detail"]
        assert scene.pip.put_back()["succeeded"]
        assert scene.run_skill("door_open")["succeeded"] and scene.env.joint_q("door_slide") > 0.27
    finally:
        scene.close()


def test_transfer_between_the_two_tubes():
    rep = execute_program(_prog({"action": "transfer_liquid", "source": "15 mL centrifuge tube",
                                 "target": "second 15 mL centrifuge tube"},
                                {"action": "transfer_liquid", "source": "second 15 mL centrifuge tube",
                                 "target": "third 15 mL centrifuge tube"}), seed=7)
    first, second = rep["steps"]
    assert first["status"] == "succeeded" and "substitution" not in first, first.get("detail")
    assert [r["skill"] for r in first["results"]] == ["pipette_pick", "tip_into_tube", "aspirate", "tip_into_tube_b",
                                                      "dispense", "pipette_return"]  # the next step is not run
    assert first["volumes_ml"]["tube"] == 0.0 and first["volumes_ml"]["tube_b"] == 5.0
    # the third tube would be the second one again: unsupported, saying so, and nothing moved
    assert second["mode"] == "unsupported" and "both are played by the scene's one second 15 mL" in second["detail"]
