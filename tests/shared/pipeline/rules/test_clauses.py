from protoact.pipeline.rules.clauses import normalise, read_protocol, split_clauses, split_protocol


def test_split_protocol_steps_and_initial_state():
    text = "Initial state: Fibroblasts are grown in MEM.\n\n1. Spin the tubes.\n2) Add buffer.\n(3) Rinse."
    parsed = split_protocol(text)
    assert parsed.initial_state == "Fibroblasts are grown in MEM."
    assert [label for label, _ in parsed.steps] == ["1", "2", "3"]


def test_clauses_split_on_verbs_and_conditions():
    clauses = split_clauses("a", "Centrifuge at 300 × g for 4 min, discard the supernatant, and resuspend the pellet.")
    assert [c.text.split()[0].lower() for c in clauses] == ["centrifuge", "discard", "resuspend"]
    assert clauses[0].force == "300g" and clauses[0].duration == "4min"
    cond = split_clauses("b", "When the cells round up, add 3 mL of medium.")
    assert cond[0].condition == "the cells round up" and cond[0].volume == "3mL"


def test_normalise_latex_density():
    assert "5 × 10^5" in normalise(r"dilute to (5 \times 10^5) cells/mL")


def test_read_protocol_unnumbered_paragraphs():
    initial, clauses = read_protocol("Add 1 mL of PBS to the dish.\nShake the dish gently.")
    assert initial is None and len(clauses) == 2
