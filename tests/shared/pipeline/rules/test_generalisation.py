"""Round-5 rules (wording not in the development set), each on made-up protocol text in varied styles:
imperative and passive, numbered and prose, rpm / × g / g, min / minutes, °C / ℃, twice / 3x."""

import re

from protoact.action_space import validate_program
from protoact.ir import parse_ir, write_ir
from protoact.pipeline.rules import RulesBackend
from protoact.pipeline.rules.mapper import ir_to_program


def y0_text(protocol: str) -> str:
    y0, _, _ = RulesBackend().parse(protocol, [])
    text = write_ir(y0)
    assert write_ir(parse_ir(text)) == text  # Y0 round-trips
    return text


def program(protocol: str) -> list[dict]:
    prog, _, _ = ir_to_program(parse_ir(y0_text(protocol)))
    assert validate_program(prog) == []
    return [a for s in prog["stages"] for a in s["subtasks"]]


def actions(protocol: str) -> list[str]:
    return [a["action"] for a in program(protocol)]


# ---------------------------------------------------------------- no-density dilution
def test_dilution_with_an_amount_and_no_density_is_an_addition():
    text = y0_text("Initial state: 3 mL of bone marrow aspirate is held in a 50 mL centrifuge tube.\n"
                   "1. Dilute the aspirate with 3 mL of HBSS and mix gently.")
    assert "trypan" not in text and "V mL" not in text
    assert "culture dish" not in text  # the initial state's tube is the vessel
    acts = program("Initial state: 3 mL of bone marrow aspirate is held in a 50 mL centrifuge tube.\n"
                   "1. Dilute the aspirate with 3 mL of HBSS and mix gently.")
    assert [a["action"] for a in acts] == ["aspirate", "dispense", "shake"]
    assert acts[0]["object"] == "HBSS" and acts[0]["amount"] == "3mL"
    assert acts[1]["place"] == "50 mL centrifuge tube"


def test_dilution_to_a_density_still_counts_first():
    acts = actions("Initial state: K562 cells are suspended in 10 mL of RPMI 1640 in a 15 mL centrifuge tube.\n"
                   "Dilute the cells with RPMI 1640 to 2×10^5 cells/mL.")
    assert acts.index("count_cells_trypan_blue") < acts.index("cell_dilution")


def test_the_diluted_liquid_is_no_new_dilution():
    text = y0_text("1. The blood was diluted with 4 mL of saline.\n2. Seed 100 μL of the diluted suspension into each well of the 96-well plate.")
    assert text.count("V mL") == 0
    assert "seed 100 μL" in text


# ---------------------------------------------------------------- layering and collecting a layer
def test_layering_adds_to_the_new_tube_then_moves_the_liquid_onto_it():
    acts = program("Initial state: 4 mL of diluted cord blood is held in a 15 mL centrifuge tube.\n"
                   "1. Pipette 3 mL of Percoll into a new 15 mL centrifuge tube, then carefully layer the cord blood onto it.")
    assert [a["action"] for a in acts] == ["aspirate", "dispense", "transfer_liquid"]
    assert acts[1]["place"] == "new 15 mL centrifuge tube"
    assert acts[2]["source"] == "15 mL centrifuge tube" and acts[2]["target"] == "new 15 mL centrifuge tube"


def test_put_a_measured_liquid_is_an_addition():
    assert actions("1. Put 2 mL of Histopaque into a sterile 15 mL tube.") == ["aspirate", "dispense"]


def test_collecting_a_layer_is_one_transfer_into_the_ordinal_tube():
    text = y0_text("Initial state: Diluted blood is held in a 50 mL centrifuge tube.\n"
                   "1. Spin at 800g for 20 minutes.\n"
                   "2. Aspirate the buffy coat layer at the interface and transfer it into a third 50 mL tube.")
    assert "V mL" not in text  # "a third 50 mL tube" is no fraction
    assert "supernatant" not in text  # the layer is kept, nothing is discarded
    acts = program("Initial state: Diluted blood is held in a 50 mL centrifuge tube.\n"
                   "1. Spin at 800g for 20 minutes.\n"
                   "2. Aspirate the buffy coat layer at the interface and transfer it into a third 50 mL tube.")
    names = [a["action"] for a in acts]
    assert names[-1] == "transfer_liquid" and names.count("transfer_liquid") == 1
    assert acts[-1]["target"] == "third 50 mL tube"
    assert next(a for a in acts if a["action"] == "set_centrifuge")["force"] == "800g"


# ---------------------------------------------------------------- count modifiers
def test_count_sentence_repeats_the_named_cycle():
    protocol = ("Initial state: Monocytes are held in a 15 mL centrifuge tube.\n"
                "1. Rinse the cells: add 5 mL of HBSS, resuspend, centrifuge at 1200 rpm for 5 minutes and discard the supernatant. Repeat 3x.")
    text = y0_text(protocol)
    assert not re.search(r"\b(?:total|repeat 3x)\b", text.split("Repeat Subtasks")[0], re.I)
    m = re.search(r"Repeat Subtasks (\d+)–(\d+) for a total of three times", text)
    assert m
    first = re.search(rf"Subtask {m.group(1)}: (.+)", text).group(1)
    last = re.search(rf"Subtask {m.group(2)}: (.+)", text).group(1)
    assert "5 mL of HBSS" in first and "supernatant" in last
    acts = program(protocol)
    assert next(a for a in acts if a["action"] == "set_centrifuge")["speed"] == "1200r/min"
    assert [a["action"] for a in acts].count("resuspension") == 1


def test_count_in_its_own_numbered_step_repeats_the_step_before():
    protocol = ("Initial state: Lymphocytes are held in a 15 mL centrifuge tube.\n"
                "1. Add 10 mL of PBS, resuspend, centrifuge at 300 × g for 8 min and discard the supernatant.\n"
                "2. Wash twice in total.")
    text = y0_text(protocol)
    assert "Total is available" not in text and "of total" not in text
    assert re.search(r"Repeat Subtasks 1–\d+ for a total of two times", text)


def test_passive_wash_with_count():
    text = y0_text("Initial state: Fibroblasts are cultured in MEM in a T25 flask.\n"
                   "The spent medium was removed. The cells were washed twice with PBS.")
    assert re.search(r"aspirate 2 mL of PBS and dispense it into the T25 flask", text)
    assert "for a total of two times" in text


def test_2x_wash_with_volume():
    protocol = "Initial state: Fibroblasts are cultured in MEM in a T25 flask.\n1. Wash the monolayer 2x with 3 mL of DPBS."
    assert "Repeat Subtasks 1–3 for a total of two times." in y0_text(protocol)
    acts = program(protocol)
    assert [a["action"] for a in acts][:4] == ["aspirate", "dispense", "shake", "discard_medium"]
    assert acts[0]["object"] == "DPBS" and acts[0]["amount"] == "3mL"


# ---------------------------------------------------------------- stop digestion / until a state
def test_stop_digestion_is_an_addition_not_an_incubation():
    text = y0_text("Initial state: MRC-5 cells are cultured in MEM supplemented with 10% FBS in a T75 flask.\n"
                   "1. Add 2 mL of trypsin-EDTA and incubate at 37℃ for 3 minutes until the cells detach.\n"
                   "2. Neutralise the trypsin with 6 mL of complete medium.")
    assert text.count("Place the T75 flask into the incubator.") == 1
    assert "aspirate 6 mL of MEM supplemented with 10% FBS and dispense it into the T75 flask" in text
    acts = actions("Initial state: MRC-5 cells are cultured in MEM supplemented with 10% FBS in a T75 flask.\n"
                   "1. Add 2 mL of trypsin-EDTA and incubate at 37℃ for 3 minutes until the cells detach.\n"
                   "2. Neutralise the trypsin with 6 mL of complete medium.")
    # the incubation "until" a state ends with a microscope check before the medium goes in
    assert acts.index("microscopic_observe") < len(acts) - 2


def test_container_short_name_is_the_current_one():
    text = y0_text("Initial state: HepG2 cells grow in a T75 flask in MEM with 5% FBS.\n"
                   "Remove the medium from the flask. Transfer 1 mL of the suspension into a new T25 flask holding 4 mL of MEM. "
                   "Return the new flask to the incubator.")
    assert "the flask" not in text.replace("T75 flask", "").replace("T25 flask", "")
    assert "new flask" not in text
    assert "aspirate 4 mL of MEM and dispense it into the new T25 flask" in text


def test_mix_by_pipetting_is_a_resuspension():
    acts = actions("Initial state: Cells are resuspended in 5 mL of medium in a 15 mL centrifuge tube.\n"
                   "Mix the suspension by pipetting and count the cells with trypan blue.")
    assert acts[:2] == ["resuspension", "count_cells_trypan_blue"]


def test_trypsin_is_swirled_over_the_layer_and_prose_style_reads_the_same():
    prose = ("Initial state: A549 cells grow in a 60 mm dish in F-12K medium.\n"
             "The medium is aspirated from the dish. 1 mL of 0.05% trypsin was added and the dish was incubated at 37 °C "
             "for 5 min until the cells detached. Neutralize the trypsin with 4 mL of F-12K medium.")
    acts = actions(prose)
    i = acts.index("dispense")
    assert acts[i + 1] == "shake"  # spread the trypsin
    assert acts.count("put_into_incubator") == 1 and "microscopic_observe" in acts


def test_paired_ingredients_stay_in_the_liquid_name():
    text = y0_text("Initial state: Cells are cultured in DMEM in a T75 flask.\n1. Rinse the flask with 5 mL of DPBS without calcium and magnesium.")
    assert "5 mL of DPBS without calcium and magnesium" in text


# ================================================================ round 6 (passive, shorthand, prose)
from protoact.pipeline.rules.clauses import normalise, passive_to_imperative, read_protocol  # noqa: E402


def clause_texts(protocol: str) -> list[str]:
    return [c.text for c in read_protocol(protocol)[1]]


# ---------------------------------------------------------------- passive_to_imperative
def test_passive_pelleted_is_a_centrifugation():
    assert passive_to_imperative("The cells were pelleted at 250 x g for 4 min") == "centrifuge the cells at 250 x g for 4 min"
    acts = actions("Initial state: U937 cells are suspended in 12 mL of RPMI 1640 in a 15 mL centrifuge tube.\n"
                   "1. The cells were pelleted at 250 x g for 4 min.")
    assert acts[:3] == ["put_into_centrifuge", "set_centrifuge", "start_device"]


def test_passive_phrasal_verbs_and_adverbs():
    assert passive_to_imperative("the pellet was then taken up in 3 mL of IMDM") == "resuspend the pellet in 3 mL of IMDM"
    assert passive_to_imperative("the supernatant is poured off") == "pour off the supernatant"
    assert passive_to_imperative("the tissue was finely minced with a scalpel") == "mince the tissue with a scalpel"
    assert passive_to_imperative("The monolayer was gently rinsed twice with HBSS") == "rinse the monolayer gently twice with HBSS"
    # conditions and findings stay as they are
    assert passive_to_imperative("after the cells were washed") == "after the cells were washed"


def test_passive_coordination_splits_each_verb():
    texts = clause_texts("2. The whole suspension was poured into a 15 mL centrifuge tube and was spun at 200 × g for "
                         "6 min, after which the supernatant was aspirated.")
    assert texts == ["pour the whole suspension into a 15 mL centrifuge tube", "centrifuge at 200 × g for 6 min",
                     "aspirate the supernatant"]
    texts = clause_texts("4. Finally the cells are taken up in 3 mL of IMDM, plated into a 6-well plate, and cultured at 37 °C.")
    assert texts == ["Finally resuspend the cells in 3 mL of IMDM", "seed into a 6-well plate", "culture at 37 °C"]


def test_passive_protocol_gives_the_same_program_as_the_imperative():
    passive = ("Initial state: K562 cells are suspended in 8 mL of RPMI 1640 in a T25 flask.\n"
               "1. The cell suspension was transferred to a 15 mL centrifuge tube and was centrifuged at 300 × g for 5 min, "
               "after which the supernatant was discarded.\n"
               "2. The pellet was resuspended in 4 mL of RPMI 1640.")
    active = ("Initial state: K562 cells are suspended in 8 mL of RPMI 1640 in a T25 flask.\n"
              "1. Transfer the cell suspension to a 15 mL centrifuge tube, centrifuge at 300 × g for 5 min, then discard the supernatant.\n"
              "2. Resuspend the pellet in 4 mL of RPMI 1640.")
    assert actions(passive) == actions(active)


def test_brought_to_a_density_is_a_dilution():
    text = y0_text("Initial state: NK-92 cells are suspended in 6 mL of alpha-MEM in a 15 mL centrifuge tube.\n"
                   "1. The suspension was brought to 3 × 10^5 cells/mL with the same medium.")
    assert "V mL" in text and "trypan blue" in text.lower()
    assert "V mL of alpha-MEM" in text  # "the same medium" is the medium used last


# ---------------------------------------------------------------- finding_is_observed_state
def test_finding_after_inspection_is_the_checkpoint():
    text = y0_text("Initial state: THP-1 cells are grown in a T25 flask in RPMI 1640 in an incubator.\n"
                   "1. The flask was taken out of the incubator and the cells were examined under a microscope. "
                   "The cells were found to be round and free-floating.")
    assert "Monitor Condition: The cells are round and free-floating." in text
    assert text.count("incubator") <= 3  # no invented incubation from the finding
    assert "Remove the T25 flask from the incubator and place it in the microscopic observation area." in text


# ---------------------------------------------------------------- terse_shorthand
def test_terse_shorthand_is_expanded():
    out = normalise("Spin 800 rpm, 3 min, RT. Discard sup. Take up in 2 mL RPMI + 5% FCS w/ pen/strep. "
                    "Incubate o/n. Add 20 μL MTT/well. Read A570; calc. % viability.")
    assert "room temperature" in out and "Discard supernatant." in out
    assert "2 mL of RPMI supplemented with 5% FCS with pen/strep" in out
    assert "overnight" in out and "20 μL of MTT per well" in out
    assert "Read the absorbance at 570 nm" in out and "calculate % viability" in out


def test_shorthand_leaves_cell_lines_and_container_sizes_alone():
    out = normalise("A431 cells in a 50 mL tube; add 5 mL PBS to a 15 mL centrifuge tube. The OD600 was noted.")
    assert out.startswith("A431 cells in a 50 mL tube")
    assert "5 mL of PBS to a 15 mL centrifuge tube" in out
    assert "the absorbance at 600 nm" in out


def test_terse_protocol_reads_like_the_long_one():
    acts = program("Initial state: MCF-7 cells, ~4 mL susp. in DMEM + 10% FBS in a 15 mL centrifuge tube, RT.\n"
                   "1. Spin 1200 rpm, 4 min. Discard sup.\n"
                   "2. Resuspend pellet in 3 mL DMEM + 10% FBS.\n"
                   "3. Add 15 μL WST-1/well. Read A440.")
    names = [a["action"] for a in acts]
    assert names[:5] == ["put_into_centrifuge", "set_centrifuge", "start_device", "take_out_centrifuge", "discard_supernatant"]
    assert "dispense" in names and "measure_cell_viability" in names and any(a.get("object") == "DMEM supplemented with 10% FBS" for a in acts)
    assert not any(str(a.get("object")) == "sup" for a in acts)


def test_added_drug_dilution_is_no_cell_dilution():
    acts = actions("Initial state: cells are attached in a 96-well plate.\n"
                   "1. Remove medium from wells; add 50 μL compound dilution/well.")
    assert "cell_dilution" not in acts and "count_cells_trypan_blue" not in acts


# ---------------------------------------------------------------- prose rules
def test_each_wash_spells_the_cycle():
    text = y0_text("Initial state: A cell pellet is in a 15 mL centrifuge tube.\n"
                   "The pellet is then washed three times with 4 mL of HBSS; in each wash the cells are resuspended in the HBSS, "
                   "centrifuged at 250 × g for 4 min, and the supernatant is removed.")
    assert "aspirate 4 mL of HBSS" in text
    assert text.count("HBSS and dispense") == 1  # "in the HBSS" is no second addition
    assert re.search(r"Repeat Subtasks \d+–\d+ for a total of three times", text)


def test_purpose_clause_is_no_step_but_the_next_instruction_stays():
    texts = clause_texts("3. Rinse the mesh with 2 mL of PBS so that no cells are lost, then incubate the tube at 37 °C for 10 min.")
    assert texts == ["Rinse the mesh with 2 mL of PBS", "incubate the tube at 37 °C for 10 min"]


def test_strainer_after_through_and_the_tube_it_sits_on():
    acts = program("Initial state: A digested liver suspension is in a 25 mL conical flask.\n"
                   "The suspension is passed through a 100 μm nylon strainer sitting on a 50 mL centrifuge tube.")
    flt = next(a for a in acts if a["action"] == "filter_cell_suspension")
    assert flt["filter_tool"] == "100μm nylon strainer"  # the tool after "through", not the verb "passed"/"filter"
    assert flt["source"] == "25 mL conical flask" and flt["target"] == "50 mL centrifuge tube"


def test_digestion_in_a_shaking_water_bath_with_a_short_container_name():
    text = y0_text("Initial state: Minced spleen fragments are in a 10 mL glass flask.\n"
                   "Four millilitres of 0.2% collagenase I are added, and the flask is digested at 37 °C in a shaking water bath for 20 min.")
    assert "aspirate 4 mL of 0.2% collagenase I and dispense it into the 10 mL glass flask" in text
    assert "Place the 10 mL glass flask into the shaking water bath." in text
    assert "37°C and 20 min" in text


def test_mincing_then_moving_fragments_with_forceps():
    acts = program("Initial state: A mouse spleen lies in a 35 mm dish.\n"
                   "The spleen is first minced with curved scissors into pieces of about 2 mm³, and the pieces are moved with "
                   "forceps into a 15 mL centrifuge tube.")
    names = [a["action"] for a in acts]
    assert names[:2] == ["cut_in_piece", "transfer"]
    assert acts[1].get("object") == "pieces" and acts[1].get("target") == "15 mL centrifuge tube"


def test_seed_without_volume_takes_the_whole_resuspension():
    text = y0_text("Initial state: A cell pellet is in a 15 mL centrifuge tube.\n"
                   "1. Resuspend the pellet in 3 mL of RPMI 1640 and seed into a new T25 flask.")
    assert "seed 3 mL of the cell suspension" in text


def test_serial_dilution_in_terse_style():
    acts = actions("Initial state: cells are attached in a 96-well plate.\n"
                   "1. Make 3-fold serial dilutions of doxorubicin in RPMI + 10% FBS.")
    assert acts == ["gradient_dilution"]


# ================================================================ round 7: bench-note layout and wording
# (made-up sentences; none copied from examples/)


def test_bullet_step_each_bullet_is_a_step():
    _, clauses = read_protocol("Initial state: HeLa cells in a T25 flask.\n- Aspirate the medium.\n- Add 3 mL of PBS.\n* Swirl the flask.")
    assert [c.text for c in clauses] == ["Aspirate the medium", "Add 3 mL of PBS", "Swirl the flask"]


def test_step_heading_with_sub_steps_is_no_instruction():
    _, clauses = read_protocol("1. Wash\n(a) Add 2 mL of HBSS to the dish.\n(b) Aspirate the HBSS.\n2. Detach\n(a) Add 1 mL of trypsin.")
    assert [c.text for c in clauses] == ["Add 2 mL of HBSS to the dish", "Aspirate the HBSS", "Add 1 mL of trypsin"]


def test_day_header_gives_the_next_step_its_wait():
    _, clauses = read_protocol("Day 0\n1. Seed the cells into a 6-well plate and culture at 37 °C, 5% CO2.\n"
                               "Day 2 - feeding\n2. Replace the medium with 2 mL of RPMI 1640.")
    assert not any("Day" in c.text for c in clauses)
    assert any(c.text.startswith("After 2 days") for c in clauses)
    _, clauses = read_protocol("Day 1 (48 h later)\n(a) Aspirate the medium.")
    assert clauses[0].duration == "48h"


def test_next_day_prefix_is_a_24_h_wait():
    assert normalise("The next day, change the medium.").startswith("After 24 h, change")
    assert normalise("Next day: aspirate the medium.").startswith("After 24 h, aspirate")


def test_arrow_chains_the_next_action_and_names_the_device():
    t = normalise("Add 2 mL of dispase to the dish -> incubator, 37 °C / 5% CO2, 30 min.")
    assert "then incubate at 37 °C, 5% CO2" in t and "->" not in t
    assert normalise("Collect the cells -> spin down.") == "Collect the cells, then spin down."


def test_times_suffix_and_each_amount():
    assert "with 1 mL of HBSS 2 times" in normalise("Rinse the wells with HBSS x2 (1 mL each).")
    assert "× 10^6" in normalise("Dilute to 1 × 10^6 cells/mL.")  # a density keeps its sign


def test_action_gloss_in_brackets_is_dropped_after_a_rinse():
    assert normalise("Rinse the explants twice with 4 mL of HBSS (tilt, then remove).") == "Rinse the explants twice with 4 mL of HBSS."


def test_plating_is_seeding_and_vessel_count():
    t = normalise("Plate 5 mL per T25 flask (3 flasks).")
    assert t == "Seed 5 mL into each of three T25 flasks."
    assert "96-well plate" in normalise("Transfer to a 96-well plate.")  # the noun stays


def test_verbless_back_into_the_incubator_returns_the_vessel():
    assert normalise("Back into the incubator.") == "Return it to the incubator."


def test_bracket_alias_names_the_liquid():
    t = normalise("Initial state: growth medium (RPMI 1640 supplemented with 10% FBS) is at hand.\n1. Add 5 mL of growth medium.")
    assert "Add 5 mL of RPMI 1640 supplemented with 10% FBS" in t


def test_prewarmed_device_is_a_device_state_and_visual_end_point():
    text = y0_text("Initial state: A cryotube of Vero cells is kept in the liquid nitrogen tank. The heating block has been pre-warmed to 37 °C.\n"
                   "- Take the cryotube out of the liquid nitrogen tank and put it into the heating block.\n"
                   "- Keep it there until the contents have just melted, then take it out.")
    assert "The heating block has been preheated to 37°C." in text
    assert "Start the heating block" not in text and "Set the heating block" not in text
    assert "The contents have just melted" in text
    acts = actions("Initial state: A cryotube of Vero cells is kept in the liquid nitrogen tank. The heating block has been pre-warmed to 37 °C.\n"
                   "- Take the cryotube out of the liquid nitrogen tank and put it into the heating block.\n"
                   "- Keep it there until the contents have just melted, then take it out.")
    assert "start_device" not in acts


def test_dropwise_addition_moves_the_cells_into_the_tube_just_filled():
    acts = program("Initial state: Thawed NIH-3T3 cells are in a cryotube.\n"
                   "1. Put 4 mL of DMEM into a 15 mL centrifuge tube and add the cells to it dropwise.")
    tl = [a for a in acts if a["action"] == "transfer_liquid"]
    assert tl and tl[0]["source"] == "cryotube" and tl[0]["target"] == "15 mL centrifuge tube"
