"""Revisions over REST: each with its diff to the previous one, a diff between any two, revert (a new
revision, nothing deleted), approval (who and when) and the approved program for a LIMS, and the
provenance (`trace`, `sentences`) stored with every revision."""

from __future__ import annotations

import copy
import uuid

from provenance_rows import parse_with_provenance


def _revs(stack, pid):
    return stack.client.get(f"/v1/parses/{pid}/revisions", headers=stack.reviewer).json()


def _edited_y1(stack, pid, y1):
    r = stack.client.post(f"/v1/parses/{pid}/revisions", json={"author": "ann", "y1": y1}, headers=stack.reviewer)
    assert r.status_code == 202, r.text
    return stack.wait_revision(pid, r.json()["number"])


def test_parse_and_revisions_carry_their_provenance(stack):
    built = parse_with_provenance(stack)
    pid = built["parse_id"]
    parse = stack.client.get(f"/v1/parses/{pid}", headers=stack.lims).json()
    assert parse["trace"] == built["trace"] and parse["sentences"] == built["sentences"]
    assert {s["status"] for s in parse["sentences"]} == {"mapped", "not_procedural", "not_understood"}
    assert parse["approved"] is None
    rev1 = stack.client.get(f"/v1/parses/{pid}/revisions/1", headers=stack.reviewer).json()
    assert rev1["trace"] == built["trace"] and rev1["diff"] == {"against": None, "y1": None, "program": None}

    # A directly edited program has no provenance: the trace of its base does not describe it.
    program = parse["program"]
    program["stages"] = program["stages"][:1]
    r = stack.client.post(f"/v1/parses/{pid}/revisions", json={"author": "ann", "program": program},
                          headers=stack.reviewer)
    assert r.status_code == 201, r.text
    edited = stack.client.get(f"/v1/parses/{pid}", headers=stack.lims).json()
    assert edited["revision"] == 2 and edited["trace"] == [] and edited["sentences"] == []


def test_one_revision_has_its_diff_and_any_two_can_be_compared(pg_stack):
    stack = pg_stack
    pid = parse_with_provenance(stack)["parse_id"]
    y1 = stack.client.get(f"/v1/parses/{pid}", headers=stack.lims).json()["y1"]
    lines = y1.splitlines()
    last_subtask = max(i for i, line in enumerate(lines) if line.startswith("Subtask"))
    shorter = "\n".join(lines[:last_subtask] + lines[last_subtask + 1:]) + "\n"
    _edited_y1(stack, pid, shorter)  # revision 2 drops the last subtask
    _edited_y1(stack, pid, y1)  # revision 3 puts it back

    two = stack.client.get(f"/v1/parses/{pid}/revisions/2", headers=stack.reviewer).json()
    assert two["diff"]["against"] == 1
    assert f"-{lines[last_subtask]}" in two["diff"]["y1"].splitlines()
    three = stack.client.get(f"/v1/parses/{pid}/revisions/3", headers=stack.reviewer).json()
    assert f"+{lines[last_subtask]}" in three["diff"]["y1"].splitlines()

    same = stack.client.get(f"/v1/parses/{pid}/diff", params={"from": 1, "to": 3}, headers=stack.reviewer).json()
    assert same == {"parse_id": pid, "from_revision": 1, "to_revision": 3, "y1": "", "program": ""}
    back = stack.client.get(f"/v1/parses/{pid}/diff", params={"from": 3, "to": 2}, headers=stack.reviewer).json()
    assert back["y1"] == two["diff"]["y1"].replace("revision 1/", "revision 3/")
    for bad in ({"from": 1, "to": 9}, {"from": 0, "to": 1}):
        r = stack.client.get(f"/v1/parses/{pid}/diff", params=bad, headers=stack.reviewer)
        assert r.status_code in (404, 422) and r.headers["content-type"] == "application/problem+json"
    missing = stack.client.get(f"/v1/parses/{pid}/revisions/9", headers=stack.reviewer)
    assert missing.status_code == 404 and "no revision 9" in missing.json()["detail"]


def test_revert_makes_a_new_revision_and_deletes_nothing(stack):
    built = parse_with_provenance(stack)
    pid = built["parse_id"]
    original = stack.client.get(f"/v1/parses/{pid}", headers=stack.lims).json()
    program = copy.deepcopy(original["program"])
    program["stages"] = program["stages"][:1]
    assert stack.client.post(f"/v1/parses/{pid}/revisions", json={"author": "ann", "program": program},
                             headers=stack.reviewer).status_code == 201

    r = stack.client.post(f"/v1/parses/{pid}/revisions/1/revert", json={"notes": "the trim lost stages"},
                          headers=stack.reviewer)
    assert r.status_code == 201, r.text
    body = r.json()
    assert r.headers["Location"] == f"/v1/parses/{pid}/revisions/3"
    assert body["kind"] == "revert" and body["base_number"] == 1 and body["author"] == "reviewer"
    assert body["program"] == original["program"] and body["y1"] == original["y1"]
    assert body["trace"] == built["trace"] and body["diff"]["against"] == 2 and body["diff"]["program"]
    assert [x["number"] for x in _revs(stack, pid)] == [1, 2, 3]
    assert _revs(stack, pid)[1]["program"] == program  # the reverted-over revision is still there
    current = stack.client.get(f"/v1/parses/{pid}/program", headers=stack.lims)
    assert current.headers["X-ProtoAct-Revision"] == "3" and current.json() == original["program"]

    assert stack.client.post(f"/v1/parses/{pid}/revisions/8/revert", headers=stack.reviewer).status_code == 404
    refused = stack.client.post(f"/v1/parses/{pid}/revisions/1/revert", headers=stack.lims)
    assert refused.status_code == 403
    assert len(_revs(stack, pid)) == 3


def test_approval_is_recorded_and_the_lims_gets_only_the_approved_program(stack):
    pid = parse_with_provenance(stack)["parse_id"]
    program_url = f"/v1/parses/{pid}/program"
    none_yet = stack.client.get(program_url, params={"approved": "true"}, headers=stack.lims)
    assert none_yet.status_code == 404 and none_yet.json()["code"] == "not_found"
    assert stack.client.post(f"/v1/parses/{pid}/revisions/1/approval", headers=stack.lims).status_code == 403

    r = stack.client.post(f"/v1/parses/{pid}/revisions/1/approval", headers=stack.reviewer)
    assert r.status_code == 201, r.text
    approval = r.json()
    assert approval["revision"] == 1 and approval["approved_by"] == "reviewer" and approval["approved_at"]
    again = stack.client.post(f"/v1/parses/{pid}/revisions/1/approval", headers=stack.admin)
    assert again.status_code == 200 and again.json() == approval  # recorded once: who and when stay

    # A later revision does not change what the LIMS gets until it is approved too.
    first = stack.client.get(program_url, params={"approved": "true"}, headers=stack.lims)
    edited = first.json()
    edited["stages"] = edited["stages"][:1]
    assert stack.client.post(f"/v1/parses/{pid}/revisions", json={"author": "ann", "program": edited},
                             headers=stack.reviewer).status_code == 201
    approved = stack.client.get(program_url, params={"approved": "true"}, headers=stack.lims)
    assert approved.status_code == 200 and approved.headers["X-ProtoAct-Revision"] == "1"
    assert approved.headers["X-ProtoAct-Approved-By"] == "reviewer" and approved.json() == first.json()
    assert stack.client.get(program_url, headers=stack.lims).headers["X-ProtoAct-Revision"] == "2"
    parse = stack.client.get(f"/v1/parses/{pid}", headers=stack.lims).json()
    assert parse["approved"]["revision"] == 1 and parse["approved"]["approved_at"] == approval["approved_at"]

    assert stack.client.post(f"/v1/parses/{pid}/revisions/2/approval", headers=stack.reviewer).status_code == 201
    latest = stack.client.get(program_url, params={"approved": "true"}, headers=stack.lims)
    assert latest.headers["X-ProtoAct-Revision"] == "2" and latest.json() == edited
    listed = {r["number"]: r["approval"] for r in _revs(stack, pid)}
    assert listed[1]["revision"] == 1 and listed[2]["revision"] == 2
    assert stack.client.post(f"/v1/parses/{pid}/revisions/5/approval", headers=stack.reviewer).status_code == 404


def test_a_program_with_validation_problems_cannot_be_approved(pg_stack):
    from protoact.store.parses.models import Revision
    from sqlalchemy import update

    stack = pg_stack
    pid = parse_with_provenance(stack)["parse_id"]
    # As a parse with allow_invalid keeps an invalid program (the rules backend never makes one).
    problem = {"pointer": "/stages/0/subtasks/0/object", "code": "missing_parameter", "message": "needs 'object'"}
    with stack.app.state.database.unit_of_work() as uow:
        uow.session.execute(update(Revision).where(Revision.parse_id == uuid.UUID(pid))
                            .values(validation={"valid": False, "violations": [problem]}))
        uow.commit()
    r = stack.client.post(f"/v1/parses/{pid}/revisions/1/approval", headers=stack.reviewer)
    assert r.status_code == 409 and "validation problem" in r.json()["detail"]
    assert r.json()["errors"] == [problem]
    assert stack.client.get(f"/v1/parses/{pid}/program", params={"approved": "true"},
                            headers=stack.lims).status_code == 404


def test_y1_items_are_kept_with_each_revision_for_the_next_stage(pg_stack):
    """The provenance items of Y1's lines travel with a revision (stored, copied by revert, handed to
    the next revision's RefineChecker), so a note does not lose the trace of what it did not touch."""
    from protoact.provenance import Item, ValueOrigin
    from protoact.store import outbox
    from protoact.store.parses.models import Revision, Stage
    from protoact.store.parses.service import ParseService
    from sqlalchemy import select

    stack = pg_stack
    probe = parse_with_provenance(stack, provenance=False)
    items = probe["y0_items"]
    item = Item(body={"action": "discard_medium", "object": "flask"}, source=((0, 41),),
                values={"object": ValueOrigin.text(35, 40)})
    items[0]["subtasks"][0] = [item.to_dict()]
    pid = parse_with_provenance(stack, provenance=False, y0_items=items)["parse_id"]
    r = stack.client.post(f"/v1/parses/{pid}/revisions/1/revert", headers=stack.reviewer)
    assert r.status_code == 201
    with stack.app.state.database.unit_of_work() as uow:
        stored = {rev.number: rev.y1_items for rev in uow.session.scalars(
            select(Revision).where(Revision.parse_id == uuid.UUID(pid)))}
        assert stored[1] == items and stored[2] == items
        svc = ParseService(uow.session)
        rev = svc.add_review_notes(svc.get(pid), notes="1. Be gentle with the cells.", author="ann")
        outbox.discard(uow.session)
        job = svc.claim_revision(rev.id, Stage.REFINE_CHECKER.value)
        assert job.base_y1_items == items  # what RefineChecker gets with the base Y1
        svc.fail_revision(job, {"code": "test_stop", "detail": "the test stops here", "status": 500})
        uow.commit()


def test_a_real_parse_accounts_for_every_line_and_a_note_revision_keeps_its_records(stack):
    """The rules backend's own provenance through the API and the real worker (no constructed rows)."""
    from protoact.provenance import uncovered_lines

    text = ("Rinse the flask with 5 mL PBS.\n"
            "Note: the PBS should be warm.\n"
            "Centrifuge the tube at 300 x g and discard the supernatant.\n")
    protocol = stack.create_protocol(text)
    pid = stack.start_parse(protocol["id"], options={"use_rag": False, "conventions": "none"})
    parse = stack.wait_parse(pid)
    assert parse["status"] == "succeeded", parse["error"]
    assert uncovered_lines(text, [tuple(s["span"]) for s in parse["sentences"]]) == []
    by_start = {text[s["span"][0]:s["span"][1]].split()[0]: s for s in parse["sentences"]}
    assert by_start["Note:"]["status"] == "not_procedural"
    assert by_start["Centrifuge"]["status"] == "mapped"
    items = [(si, "subtasks", i) for si, st in enumerate(parse["program"]["stages"]) for i in range(len(st["subtasks"]))]
    traced = {t["path"] for t in parse["trace"]}
    assert {f"/stages/{si}/{k}/{i}" for si, k, i in items} <= traced
    force = next(t for t in parse["trace"] if "force" in t["values"])
    assert text[slice(*force["values"]["force"]["span"])] == "300 x g"

    r = stack.client.post(f"/v1/parses/{pid}", json={"author": "ann",
                          "notes": "1. Centrifuge for 5 min."}, headers=stack.reviewer)
    assert r.status_code == 202, r.text
    rev = stack.wait_revision(pid, r.json()["number"])
    assert rev["status"] == "succeeded", rev.get("error")
    assert [n["outcome"] for n in rev["note_outcomes"]] == ["applied"]
    spin = next(t for t in rev["trace"] if "force" in t["values"])
    assert spin["values"]["time"] == {"origin": "note", "note": 1}  # the text gives no duration; the note does
    assert text[slice(*spin["values"]["force"]["span"])] == "300 x g"
    assert uncovered_lines(text, [tuple(s["span"]) for s in rev["sentences"]]) == []
    pointers = {p for s in rev["sentences"] for p in s["items"]}
    assert pointers and pointers <= {t["path"] for t in rev["trace"]}


def test_notes_over_rest_need_text_and_a_reviewer_and_store_nothing_otherwise(pg_stack):
    stack = pg_stack
    pid = parse_with_provenance(stack)["parse_id"]
    for body in ({"notes": ""}, {"notes": "   "}, {}):
        r = stack.client.post(f"/v1/parses/{pid}", json=body, headers=stack.reviewer)
        assert r.status_code == 422 and r.headers["content-type"].startswith("application/problem+json"), r.text
    assert stack.client.post(f"/v1/parses/{pid}", json={"notes": "1. Spin longer."}, headers=stack.lims).status_code == 403
    assert stack.client.post(f"/v1/parses/{uuid.uuid4()}", json={"notes": "1. Spin longer."},
                             headers=stack.reviewer).status_code == 404
    assert [r["number"] for r in _revs(stack, pid)] == [1]
