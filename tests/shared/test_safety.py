"""The safety checker: a consistent item passes, the item that contradicts its sentence is flagged.

Every sentence here was written for these tests.
"""

from __future__ import annotations

import pytest
from protoact.action_space import load_action_space
from protoact.safety import lexicon as lx
from protoact.safety import review

SUP = {"action": "discard_supernatant", "object": "15 mL tube"}
MED = {"action": "discard_medium", "object": "T25 flask"}


def flagged(body, sentence):
    reason = review(body, sentence)
    assert reason is None or (isinstance(reason, str) and reason.strip())
    return reason is not None


# --- discarding vs keeping -----------------------------------------------------------------------

@pytest.mark.parametrize("sentence", [
    "Spin the tube briefly and discard the supernatant.",
    "Pour off the supernatant, keeping the pellet.",
    "Aspirate and discard the supernatant without touching the pellet.",
    "Remove the supernatant carefully with a pipette.",
    "Throw away the flow-through and put the column back in the same tube.",
    "Decant the liquid above the pellet into a waste beaker.",
])
def test_a_discard_of_the_supernatant_passes_when_the_sentence_discards_it(sentence):
    assert not flagged(SUP, sentence)


@pytest.mark.parametrize("sentence", [
    "Move the supernatant to a new tube.",
    "Transfer the supernatant into a fresh 2 mL tube and throw the pellet away.",
    "Collect the supernatant; it holds the secreted protein.",
    "Save the supernatant for the assay on the next day.",
    "Retain the supernatant and place it on ice.",
    "Take off the supernatant and put it into a labelled tube.",
    "Keep the flow-through, which now contains the peptide.",
    "Using a tip, move the pellet and remaining liquid into a fresh tube.",
])
def test_a_discard_of_the_supernatant_is_flagged_when_the_sentence_keeps_it(sentence):
    reason = review(SUP, sentence)
    assert reason is not None and "keeps" in reason


def test_discarding_the_pellet_instead_of_the_supernatant_is_flagged():
    assert "pellet" in review(SUP, "Spin again and discard the pellet.")
    assert flagged(SUP, "Discard the pellet and keep the cleared lysate.")
    assert not flagged(SUP, "Discard the supernatant and keep the pellet.")


def test_an_eluate_is_kept():
    assert flagged(SUP, "Elute the bound DNA with 30 µL of warm water into a clean tube.")
    assert flagged(SUP, "The eluate now holds the purified RNA.")
    assert not flagged(SUP, "Spin once more, discard the wash and dry the column.")


def test_discarding_a_column_after_elution_is_not_discarding_a_liquid():
    # the eluate is what the step makes; the only thing thrown away is solid
    assert flagged(SUP, "Elute with 40 µL of water and throw away the spin column.")
    assert "column" in review(SUP, "Throw away the spent column.")
    assert not flagged(SUP, "Spin the column for a minute and throw away the flow-through.")


# --- cells vs medium -----------------------------------------------------------------------------

@pytest.mark.parametrize("sentence", [
    "Aspirate the medium from the flask.",
    "Remove the old medium and add 5 mL of fresh medium.",
    "Suck off the culture medium with a Pasteur pipette.",
    "Remove the medium, leaving the attached cells in the flask.",
    "Discard the dead cells floating in the medium.",
])
def test_a_discard_of_the_medium_passes_when_the_sentence_discards_it(sentence):
    assert not flagged(MED, sentence)


@pytest.mark.parametrize("sentence", [
    "Aspirate the cells into a 10 mL serological pipette.",
    "Draw up the cell suspension and release it into the new flask.",
    "Remove the medium containing the detached cells and move it to a conical tube.",
    "Discard the cells.",
])
def test_a_discard_of_the_medium_is_flagged_when_the_cells_are_what_is_taken(sentence):
    assert flagged(MED, sentence)


def test_a_wash_without_a_discard_verb_is_left_to_the_conventions():
    # the sentence says nothing against removing the wash liquid: silence is not a flag
    assert not flagged(MED, "Rinse the monolayer twice with warm PBS.")


# --- negation and conditions ---------------------------------------------------------------------

def test_negated_discard_is_flagged_and_the_positive_one_passes():
    assert "not" in review(SUP, "Do not discard the supernatant at this stage.")
    assert "not" in review(SUP, "Don't throw away the supernatant.")
    assert not flagged(SUP, "Discard the supernatant at this stage.")


def test_a_negation_that_governs_another_verb_does_not_flag():
    assert not flagged(MED, "Aspirate the medium without disturbing the monolayer.")
    assert not flagged(MED, "Do not touch the cells; aspirate only the medium.")


def test_a_conditional_discard_is_flagged():
    assert "condition" in review(SUP, "If the supernatant looks cloudy, discard it.")
    assert "condition" in review(MED, "Replace the medium unless the cells are floating.")
    assert not flagged(SUP, "When the run ends, discard the supernatant.")


@pytest.mark.parametrize("body", [
    {"action": "set_incubator", "CO2": "5%", "temp": "-20℃"},
    MED,
    {"action": "put_into_incubator", "object": "dish"},
])
def test_optional_and_alternative_sentences_flag_every_item(body):
    for sentence in ("Optionally, leave the dish at -20 °C in methanol for ten minutes.",
                     "Alternatively the dish can be fixed in cold methanol at -20 °C.",
                     "If desired, put the dish back into the incubator."):
        assert "optional" in review(body, sentence)
    assert not flagged(body, "Leave the dish in cold methanol.")


def test_negation_flags_other_primitives_too():
    assert flagged({"action": "aspirate", "object": "pellet", "amount": "1mL"}, "Never aspirate the pellet.")
    assert not flagged({"action": "aspirate", "object": "medium", "amount": "1mL"}, "Aspirate 1 mL of medium.")
    assert flagged({"action": "start_device", "device": "centrifuge"}, "Do not start the centrifuge yet.")
    assert not flagged({"action": "start_device", "device": "centrifuge"}, "Start the centrifuge.")


# --- devices: put into vs take out ---------------------------------------------------------------

def test_put_into_the_incubator_against_a_removal():
    item = {"action": "put_into_incubator", "object": "T75 flask"}
    assert not flagged(item, "Put the T75 flask into the incubator.")
    assert not flagged(item, "Place the flask in the 37 °C incubator.")
    assert flagged(item, "Take the T75 flask out of the incubator.")
    assert flagged(item, "Remove the flask from the CO2 incubator and check it under the microscope.")


def test_passive_removal_is_read():
    item = {"action": "put_into_incubator", "object": "T75 flask"}
    assert flagged(item, "The T75 flask was removed from the incubator.")
    assert flagged(item, "After removal from the incubator, the flask is checked.")
    assert not flagged(item, "The flask was placed in the incubator.")


def test_out_and_back_in_passes_both_ways():
    sentence = "Take the plate out of the incubator, change the medium and return it to the incubator."
    assert not flagged({"action": "put_into_incubator", "object": "plate"}, sentence)
    assert not flagged({"action": "take_out_incubator", "object": "plate"}, sentence)


def test_take_out_against_a_sentence_that_only_puts_in():
    item = {"action": "take_out_incubator", "object": "plate"}
    assert not flagged(item, "Remove the plate from the incubator.")
    assert flagged(item, "Return the plate to the incubator.")
    # put in for a while: taking it out afterwards is implied
    assert not flagged(item, "Return the plate to the incubator for 48 h.")


def test_centrifuge_in_then_out_and_a_tube_named_after_it():
    put = {"action": "put_into_centrifuge", "object": "tube"}
    take = {"action": "take_out_centrifuge", "object": "tube"}
    assert not flagged(put, "Spin the tubes at 500 g for 3 min, then lift them out of the centrifuge.")
    assert flagged(put, "Lift the tubes out of the centrifuge.")
    assert not flagged(take, "Load the tubes into the centrifuge and spin at 500 g.")
    assert not flagged(take, "Move the suspension into a 15 mL centrifuge tube.")


def test_a_named_device():
    put = {"action": "put_into_device", "device": "water bath", "object": "vial"}
    take = {"action": "take_out_device", "device": "water bath", "object": "vial"}
    assert flagged(put, "Take the vial out of the water bath once the ice has melted.")
    assert not flagged(take, "Take the vial out of the water bath once the ice has melted.")
    assert not flagged(put, "Thaw the vial in a 37 °C water bath.")


# --- directions ----------------------------------------------------------------------------------

def test_transfer_direction_both_ways():
    sentence = "Transfer the supernatant to a new tube."
    right = {"action": "transfer_liquid", "source": "15 mL tube", "target": "new tube"}
    swapped = {"action": "transfer_liquid", "source": "new tube", "target": "15 mL tube"}
    assert not flagged(right, sentence)
    assert "swapped" in review(swapped, sentence)


def test_from_and_into_both_named():
    sentence = "Pipette 200 µL from the reservoir into each well of the strip."
    assert not flagged({"action": "transfer_liquid", "source": "reservoir", "target": "well"}, sentence)
    assert flagged({"action": "transfer_liquid", "source": "well", "target": "reservoir"}, sentence)


def test_a_passive_transfer_direction():
    sentence = "The tissue was moved from the dish into a fresh Petri dish with cold PBS."
    assert not flagged({"action": "transfer", "object": "tissue", "source": "dish", "target": "fresh Petri dish"}, sentence)
    assert flagged({"action": "transfer", "object": "tissue", "source": "fresh Petri dish", "target": "dish"}, sentence)


def test_seeding_and_filtering_directions():
    seed = "Seed 100 µL of the suspension from the reservoir into the 96-well plate."
    assert not flagged({"action": "cell_seed", "source": "reservoir", "plate": "96-well plate", "volume": "100μL"}, seed)
    assert flagged({"action": "cell_seed", "source": "96-well plate", "plate": "reservoir", "volume": "100μL"}, seed)
    filt = "Pass the digest from the dish through a 70 µm strainer into a 50 mL tube."
    assert not flagged({"action": "filter_cell_suspension", "source": "dish", "filter_tool": "70 µm strainer",
                        "target": "50 mL tube"}, filt)
    assert flagged({"action": "filter_cell_suspension", "source": "50 mL tube", "filter_tool": "70 µm strainer",
                    "target": "dish"}, filt)


def test_a_destination_named_as_the_source():
    sentence = "Take 1 mL from the flask and add it to a fresh cryovial."
    assert flagged({"action": "dispense", "place": "flask", "amount": "1mL"}, sentence)
    assert not flagged({"action": "dispense", "place": "fresh cryovial", "amount": "1mL"}, sentence)


# --- British spelling and inflections ------------------------------------------------------------

def test_british_spelling_and_past_tenses():
    assert flagged(SUP, "The supernatant was collected and stored in a labelled vial.")
    assert not flagged(SUP, "The supernatant was decanted and the pellet was kept.")
    assert flagged(MED, "The cells were aspirated into a pipette and moved to a new flask.")
    assert not flagged(MED, "The spent medium was aspirated, the cells were neutralised and then centrifuged.")
    assert flagged({"action": "put_into_centrifuge", "object": "tube"},
                   "The tubes were taken out of the microcentrifuge.")
    assert not flagged(SUP, "Centrifugation was followed by pipetting off the supernatant.")


# --- items the checker has nothing to say about ---------------------------------------------------

def test_unrelated_items_and_empty_input_pass():
    assert not flagged({"action": "set_centrifuge", "force": "300g", "time": "5min"}, "Spin at 300 g for 5 min.")
    assert not flagged({"action": "microscopic_observe", "object": "flask"}, "Check the cells under the microscope.")
    assert review({"action": "discard_medium", "object": "flask"}, "   ") is None
    assert review({"object": "flask"}, "Aspirate the medium.") is None


def test_the_cue_tables_name_only_primitives_of_the_action_space():
    space = load_action_space()
    named = (set(lx.TRIGGERS) | set(lx.DIRECTIONS) | set(lx.DESTINATIONS) | set(lx.DISCARDS) | set(lx.PUT_INTO)
             | set(lx.TAKE_OUT) | set(lx.DESTRUCTIVE))
    missing = {a for a in named if space.primitive("action", a) is None}
    assert not missing
    for action, (src, dst) in lx.DIRECTIONS.items():
        params = space.primitive("action", action).parameters
        assert src in params and dst in params
    for action, key in lx.DESTINATIONS.items():
        assert key in space.primitive("action", action).parameters


def test_review_of_one_sentence_gives_the_same_answer_every_time():
    sentence = "Move the supernatant to a new tube."
    assert review(SUP, sentence) == review(SUP, sentence)


# --- everyday cell-culture sentences: what passes and what is flagged ------------------------------

PI = {"action": "put_into_incubator", "object": "flask"}
TI = {"action": "take_out_incubator", "object": "flask"}
PC = {"action": "put_into_centrifuge", "object": "tube"}
TC = {"action": "take_out_centrifuge", "object": "tube"}


@pytest.mark.parametrize(("body", "sentence", "expected"), [
    (SUP, "Spin at 300 × g for five minutes, then discard the supernatant.", False),
    (SUP, "Aspirate the supernatant, leaving the pellet undisturbed.", False),
    (MED, "Carefully aspirate the medium without aspirating the cells.", False),
    (MED, "Add 2 mL trypsin and incubate for 3 min; then remove the trypsin.", False),
    (MED, "Pipette the cell suspension up and down and transfer it to a 15 mL tube.", True),
    (SUP, "Transfer the cells to a 15 mL tube and centrifuge at 200 g for 5 min.", False),
    (SUP, "After centrifugation, take off the supernatant and bring the cells up in fresh medium.", False),
    (SUP, "Spin down the cells and keep the supernatant for ELISA.", True),
    (SUP, "Centrifuge the lysate and move the cleared supernatant into a fresh tube.", True),
    (MED, "When the cells reach 80% confluence, aspirate the medium.", False),
    (MED, "Gently tap the flask to detach the cells, then draw them up with a pipette.", True),
    (SUP, "The pellet should not be discarded.", True),
    (SUP, "Discard the supernatant but not the pellet.", False),
    (MED, "Harvest the cells and spin them at 300 g.", False),
    (SUP, "Take off and discard the supernatant, which holds the unwanted primers.", False),
    (SUP, "Drain off the extra liquid with a paper tissue.", False),
    (SUP, "Keeping clear of the pellet, move up to 500 µL of supernatant to a fresh tube.", True),
    (SUP, "Move the supernatant (spun twice) into a fresh tube.", True),
    (PI, "Take the plate out of the incubator and remove the medium.", True),
    (TI, "Remove the dish from the incubator and look at it under the microscope.", False),
    (TI, "Put the flask back in the incubator.", True),
    (TI, "Incubate the cells in the incubator at 37 °C for 24 h.", False),
    (PI, "Incubate the cells in the incubator at 37 °C for 24 h.", False),
    ({"action": "transfer", "object": "flask", "source": "incubator", "target": "biosafety cabinet"},
     "Move the flask from the incubator to the biosafety cabinet.", False),
    ({"action": "transfer", "object": "flask", "source": "biosafety cabinet", "target": "incubator"},
     "Move the flask from the incubator to the biosafety cabinet.", True),
    ({"action": "pick_and_place", "object": "flask", "place": "incubator"}, "Take the flask out of the incubator.", True),
    ({"action": "pick_and_place", "object": "flask", "place": "bench"},
     "Take the flask out of the incubator and set it on the bench.", False),
    (MED, "Discard the medium and wash the cells with 5 mL PBS, then discard the PBS.", False),
    (MED, "Aspirate the medium, add trypsin and incubate for 5 min, then neutralise and transfer the cells to a tube.", False),
    (MED, "Aspirate the cell suspension with a 5 mL pipette.", True),
    (SUP, "Resuspend the pellet in 1 mL and transfer the suspension to a cryovial.", True),
    (MED, "Remove 10 µL of the cell suspension for counting.", True),
    (SUP, "Remove the supernatant down to 100 µL and resuspend the pellet.", False),
    (SUP, "Remove the supernatant by aspiration.", False),
    (SUP, "The supernatant is removed and the pellet is resuspended in medium.", False),
    (SUP, "The cells were harvested and the supernatant was discarded.", False),
    (MED, "The medium is not removed.", True),
    (SUP, "Never discard the flow-through before checking it.", True),
    (TI, "Keep the flask in the incubator until the cells are confluent.", False),
    (TI, "Return the flask to the incubator and culture overnight.", False),
    (TC, "Put the tubes in the centrifuge, balance them, and spin at 300 g for 5 min.", False),
    (PC, "Take the tubes from the rack and place them in the centrifuge.", False),
    ({"action":"put_into_device","device":"water bath","object":"vial"},"Cells were taken from the liquid nitrogen tank and placed in a 37 °C water bath.", False),
    ({"action":"take_out_device","device":"water bath","object":"vial"},"Cells were taken from the liquid nitrogen tank and placed in a 37 °C water bath.", False),
    ({"action":"pick_and_place","object":"tube","place":"rack"},"Move the tube from the rack to the centrifuge.", True),
    ({"action":"cell_seed","source":"T25 flask","plate":"6-well plate","volume":"1mL"},"Transfer 1 mL of cells from the T25 flask into each well of a 6-well plate.", False),
    ({"action":"cell_seed","source":"6-well plate","plate":"T25 flask","volume":"1mL"},"Transfer 1 mL of cells from the T25 flask into each well of a 6-well plate.", True),
    ({"action":"filter_cell_suspension","source":"dish","filter_tool":"strainer","target":"new 50 mL tube"},"Filter the suspension through a 40 µm strainer into a new 50 mL tube.", False),
    ({"action":"filter_cell_suspension","source":"new 50 mL tube","filter_tool":"strainer","target":"dish"},"Filter the suspension through a 40 µm strainer into a new 50 mL tube.", True),
    (SUP, "Centrifuge the tubes, decant the supernatant and resuspend the pellet in buffer.", False),
    (SUP, "Pipette off and keep the supernatant.", True),
    (SUP, "Pour off the supernatant into a fresh tube.", True),
    (SUP, "Pour off the supernatant.", False),
    (SUP, "Decant the supernatant into a waste bottle.", False),
    (SUP, "Decant.", False),
    (MED, "Tip off the old medium.", False),
    (SUP, "Remove and discard the supernatant.", False),
    (MED, "Discard the remaining medium and keep the cells on ice.", False),
    (SUP, "Carefully remove the upper aqueous phase and place it in a new tube.", True),
    (SUP, "Collect the cells by spinning at 300 g and throw away the supernatant.", False),
    (MED, "Without removing the medium, add 1 mL of fresh medium.", True),
    (MED, "Do not let the monolayer dry; remove the PBS and add medium at once.", False),
    (MED, "Take care not to aspirate the cells when removing the medium.", False),
    (SUP, "Avoid disturbing the pellet while you aspirate the supernatant.", False),
    (SUP, "Don't pour off the supernatant yet.", True),
    (SUP, "The supernatant must not be discarded: it contains the secreted antibody.", True),
    (SUP, "Discard the supernatant unless it is needed for the assay.", True),
    (SUP, "Should the pellet be loose, spin again before discarding the supernatant.", True),
    (MED, "Gently wash off the loosely attached cells and discard the wash.", False),
    (MED, "Aspirate the floating dead cells together with the medium.", False),
    (MED, "Remove the cell layer with a scraper and transfer it to a tube.", True),
    (MED, "The cell pellet was discarded by mistake; start again.", True),
    (PI, "The plate was taken out of the incubator for imaging.", True),
    (PI, "Return the flask to the CO2 incubator.", False),
    (PI, "The dish is kept in the incubator overnight.", False),
    (PC, "Take the tubes out of the rotor.", True),
    (PC, "Place the tubes into the rotor, opposite each other.", False),
    (TI, "Keep the dish in the incubator.", True),
    (SUP, "Siphon off the liquid above the beads and keep the beads.", False),
    (SUP, "Remove the beads and keep the liquid.", True),
    (MED, "Replace the spent medium with fresh medium.", False),
    (MED, "Swap the medium for fresh medium every two days.", False),
    (SUP, "Collect the pellet by centrifugation and aspirate the supernatant.", False),
    (SUP, "Save the pellet; throw away the supernatant.", False),
    (SUP, "Save the supernatant; throw away the pellet.", True),
    (MED, "Once the cells have detached, collect them together with the medium in a tube.", True),
    (PI, "After 24 h in the incubator, take the plate out and change the medium.", True),
    (PI, "Take the plate out, then return it to the incubator.", False),
    (TI, "After a day in the incubator, the cells are counted.", False),
])
def test_everyday_sentences(body, sentence, expected):
    assert flagged(body, sentence) is expected



def test_nouns_that_are_also_verbs():
    # "plate", "layer", "spin" are verbs elsewhere; here they name things
    assert not flagged(SUP, "Gently decant the staining solution from the plate.")
    assert not flagged(SUP, "Pipette off the upper ethanol layer.")
    assert "column" in review(SUP, "Throw away the spin column.")


def test_passives_with_adverbs_and_a_be_verb_further_back():
    assert flagged(SUP, "The supernatant is then moved to a fresh tube.")
    assert flagged(SUP, "The supernatant was then gently collected.")
    assert not flagged(SUP, "The supernatant was carefully poured off.")
    # the "is" of an earlier clause does not make a later verb passive
    assert not flagged(MED, "Once the sample is through the filter, take out the membrane with tweezers.")


def test_a_sentence_that_ends_on_its_verb():
    assert flagged(SUP, "Take off the supernatant and transfer")
    assert not flagged(SUP, "Take off the supernatant and discard")


def test_any_text_and_any_item_give_none_or_a_reason():
    import random
    import string

    vocabulary = ["the", "a", "supernatant", "medium", "cells", "pellet", "discard", "aspirate", "remove", "from", "into", "to", "incubator", "centrifuge", "not", "do", "if", "optionally", ",", ";", ".", "(", ")", "it", "them", "and", "then", "new", "tube", "flask", "5", "mL", "was", "is", "removed", "transfer", "keep", "collect", "elute", "column", "out", "of", "back", "in", "-", "up", "off", "pour", "pipette"]
    actions = [*lx.TRIGGERS, "put_into_device", "take_out_device", "repeat", "no_such_action"]
    rnd = random.Random(7)
    for _ in range(2000):
        if rnd.random() < 0.2:
            sentence = "".join(rnd.choice(string.printable + "µ℃×–’") for _ in range(rnd.randint(0, 60)))
        else:
            sentence = " ".join(rnd.choice(vocabulary) for _ in range(rnd.randint(0, 25)))
        body = {"action": rnd.choice(actions), "object": rnd.choice(["tube", "new tube", None, 3, ""]),
                "source": rnd.choice(["flask", None]), "target": "tube", "place": rnd.choice(["tube", ""]),
                "device": rnd.choice(["water bath", "", None, 5, "-"])}
        reason = review(body, sentence)
        assert reason is None or (isinstance(reason, str) and reason)


def test_more_british_spellings():
    assert not flagged(SUP, "Discard the colourless supernatant and keep the homogenised pellet.")
    assert flagged(SUP, "Decant the supernatant into a labelled 2 ml tube.")
    assert flagged({"action": "put_into_centrifuge", "object": "tube"},
                   "The homogenised sample was lifted out of the centrifuge.")
    assert not flagged({"action": "put_into_centrifuge", "object": "tube"},
                       "The neutralised suspension was centrifuged at 200 g.")


def test_a_container_read_as_the_liquid_to_draw_up_is_refused():
    reason = review({"action": "aspirate", "object": "clean 1.5 mL tube", "amount": "appropriate volume"},
                    "Set the spin column into a clean 1.5 mL tube, then add 50 µL of elution buffer.")
    assert reason is not None and "container" in reason
    assert review({"action": "aspirate", "object": "elution buffer", "amount": "50μL"},
                  "Set the spin column into a clean 1.5 mL tube, then add 50 µL of elution buffer.") is None


# --- a liquid's name that holds an amount ----------------------------------------------------------

@pytest.mark.parametrize("name, refused", [
    ("either 2 or 0.5 mL of lysate", True),  # alternatives: which amount is not read
    ("250 or 400 µL of buffer", True),
    ("DAB chromogen + 1 mL substrate buffer", True),  # two liquids in one name
    ("medium containing 100 mL/L serum", False),  # a concentration
    ("PBS", False),
])
def test_drawing_up_a_liquid_whose_name_holds_an_amount_is_flagged(name, refused):
    assert flagged({"action": "aspirate", "object": name, "amount": "1mL"}, "Add 1 mL of it to the tube.") is refused
