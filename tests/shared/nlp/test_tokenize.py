from protoact.nlp.tokenize import segments, tokenize


def words(text: str) -> list[str]:
    return [t.text for t in tokenize(text)]


def test_tokens_slice_back_to_their_text():
    text = "Spin at ~9,500xg for 3min, then add 0,5 ml of buffer (pH 7.2) at 4°C."
    for t in tokenize(text):
        assert text[t.start:t.end] == t.text


def test_numbers_stay_whole_and_units_come_apart():
    assert words("~9,500xg") == ["~", "9,500", "xg"]
    assert words("0,5 ml") == ["0,5", "ml"]
    assert words("2.5mL") == ["2.5", "mL"]
    assert words("4°C") == ["4", "°", "C"]
    assert words("1-2 mL") == ["1", "-", "2", "mL"]


def test_the_times_sign_of_a_concentration_is_its_own_token():
    assert words("10xTBE") == ["10", "x", "TBE"]


def test_tokenize_a_slice_keeps_offsets_into_the_whole_text():
    text = "first line\nsecond line"
    tokens = tokenize(text, 11, len(text))
    assert [(t.start, t.text) for t in tokens] == [(11, "second"), (18, "line")]


def cut(text: str) -> list[str]:
    return [text[s:e] for s, e in segments(text)]


def test_lines_are_segments_and_blank_lines_are_skipped():
    assert cut("Title\n\n1. Wash the plate.\r\n2. Dry it.\n") == ["Title", "1. Wash the plate.", "2. Dry it."]


def test_prose_is_cut_into_sentences_but_not_after_abbreviations():
    text = "Warm the medium to approx. 37 °C. Then pour it into the dish. Wait 5 min. Count the cells."
    assert cut(text) == ["Warm the medium to approx. 37 °C.", "Then pour it into the dish.", "Wait 5 min.",
                         "Count the cells."]


def test_table_cells_are_segments():
    assert cut("| step | what |\n|---|---|\n| 1 | Rinse twice with saline |") == [
        "step", "what", "---", "---", "1", "Rinse twice with saline"]
    assert cut("1\tRinse twice\t5 min") == ["1", "Rinse twice", "5 min"]
