import pytest
from protoact.ir import IntermediateParse, parse_ir, write_ir
from protoact.provenance import (
    Item,
    Origin,
    SentenceRecord,
    SentenceStatus,
    ValueOrigin,
    trace_entry,
    uncovered_lines,
)


def _item() -> Item:
    return Item(body={"action": "aspirate", "object": "PBS", "amount": "2mL"}, source=((10, 30),),
                values={"object": ValueOrigin.text(22, 25), "amount": ValueOrigin.by_convention("default_volume")})


def test_value_origin_needs_its_evidence():
    with pytest.raises(ValueError, match="span"):
        ValueOrigin(Origin.TEXT)
    with pytest.raises(ValueError, match="convention"):
        ValueOrigin(Origin.CONVENTION)
    with pytest.raises(ValueError, match="bad span"):
        ValueOrigin.text(5, 2)
    assert ValueOrigin.by_note(None).to_dict() == {"origin": "note", "note": None}


def test_item_round_trip_and_trace_entry():
    item = _item()
    again = Item.from_dict(item.to_dict())
    assert again == item
    assert trace_entry("/stages/0/subtasks/1", item) == {
        "path": "/stages/0/subtasks/1", "source": [[10, 30]],
        "values": {"object": {"origin": "text", "span": [22, 25]},
                   "amount": {"origin": "convention", "convention": "default_volume"}}}
    assert Item(body={"action": "shake", "object": "flask"}).unaccounted_values() == ["object"]


def test_ir_items_survive_serialisation_but_not_a_changed_shape():
    ir = IntermediateParse.from_lists([("PBS is available.", ["Aspirate 2 mL of PBS.", "Shake."])])
    first = ir.blocks[0]
    sub = first.subtasks[0]
    from dataclasses import replace
    itemised = replace(ir, blocks=(replace(first, monitor_items=(), subtasks=(replace(sub, items=(_item(),)),
                                                                             first.subtasks[1])),))
    data = itemised.items_to_dict()
    restored = parse_ir(write_ir(itemised)).with_items(data)
    assert restored.blocks[0].subtasks[0].items == (_item(),)
    assert restored.blocks[0].subtasks[1].items is None
    assert not restored.fully_itemised
    # one more subtask: the stored items no longer fit, so none are attached
    longer = IntermediateParse.from_lists([("PBS is available.", ["a.", "b.", "c."])]).with_items(data)
    assert all(s.items is None for _, s in longer.iter_subtasks())
    assert restored == parse_ir(write_ir(itemised))  # items do not take part in equality


def test_sentence_record_and_uncovered_lines():
    text = "Title\n\n1. Add PBS.\n   \n2. Spin.\n"
    rec = SentenceRecord(span=(7, 18), status=SentenceStatus.MAPPED, items=["/stages/0/subtasks/0"])
    assert SentenceRecord.from_dict(rec.to_dict()) == rec
    assert uncovered_lines(text, [(7, 18)]) == [(0, 5), (23, 31)]
    assert uncovered_lines(text, [(0, 5), (7, 18), (23, 31)]) == []
