"""The reviewer pages over HTTP (the real app, database, broker and worker): signing in and out,
CSRF refusal, expired sessions, and bad input shown on the page with nothing stored."""

from __future__ import annotations

from datetime import timedelta

import pytest
from fastapi.testclient import TestClient
from provenance_rows import NOT_UNDERSTOOD_REASON, parse_with_provenance
from ui_helpers import csrf_of, sign_in


@pytest.fixture
def browser(stack):
    """A client with its own cookie jar (one reviewer's browser)."""
    return TestClient(stack.app, raise_server_exceptions=False)


def _revisions(stack, pid):
    return stack.client.get(f"/v1/parses/{pid}/revisions", headers=stack.reviewer).json()


def test_sign_in_sets_a_strict_http_only_session_cookie_and_sign_out_ends_it(stack, browser):
    assert browser.get("/ui/parses", follow_redirects=False).headers["location"].startswith(
        "/ui/login?reason=not_signed_in")
    r = sign_in(browser, stack.reviewer_key)
    assert r.status_code == 303 and r.headers["location"] == "/ui/parses"
    cookie = next(h for h in r.headers.get_list("set-cookie") if h.startswith("protoact_session="))
    attrs = {a.strip().split("=")[0].lower(): a.strip() for a in cookie.split(";")}
    assert "httponly" in attrs and attrs["samesite"].lower() == "samesite=strict" and attrs["path"] == "Path=/ui"
    page = browser.get("/ui/parses")
    assert page.status_code == 200 and "Signed in as" in page.text and "reviewer" in page.text
    assert "default-src 'self'" in page.headers["content-security-policy"]

    out = browser.post("/ui/logout", data={"csrf_token": csrf_of(page.text)}, follow_redirects=False)
    assert out.status_code == 303 and out.headers["location"] == "/ui/login?reason=signed_out"
    again = browser.get("/ui/parses", follow_redirects=False)
    assert again.status_code == 303 and "/ui/login" in again.headers["location"]


def test_sign_in_refuses_bad_keys_and_keys_without_the_reviewer_scope(stack, browser):
    for key, status, words in (("pak_not-a-key", 401, "invalid or revoked"), (stack.lims_key, 403, "reviewer"),
                               ("", 401, "missing API key")):
        r = sign_in(browser, key)
        assert r.status_code == status, r.text
        assert words in r.text and 'role="alert"' in r.text
        assert not any(h.startswith("protoact_session=") for h in r.headers.get_list("set-cookie"))
    admin = sign_in(browser, stack.admin_key)  # admin implies reviewer
    assert admin.status_code == 303


def test_the_login_form_needs_its_csrf_token(stack, browser):
    browser.get("/ui/login")
    r = browser.post("/ui/login", data={"api_key": stack.reviewer_key, "csrf_token": "forged"},
                     follow_redirects=False)
    assert r.status_code == 403 and "security token" in r.text
    assert not any(h.startswith("protoact_session=") for h in r.headers.get_list("set-cookie"))


def test_forms_without_the_session_csrf_token_are_refused_and_store_nothing(stack, browser):
    built = parse_with_provenance(stack)
    pid = built["parse_id"]
    sign_in(browser, stack.reviewer_key)
    for data in ({"notes": "1. Spin at 300 g."}, {"notes": "1. Spin at 300 g.", "csrf_token": "wrong"}):
        r = browser.post(f"/ui/parses/{pid}/notes", data=data)
        assert r.status_code == 403 and "security token" in r.text
    r = browser.post(f"/ui/parses/{pid}/revisions/1/approve", data={})
    assert r.status_code == 403
    assert len(_revisions(stack, pid)) == 1
    assert stack.client.get(f"/v1/parses/{pid}/program", params={"approved": "true"},
                            headers=stack.lims).status_code == 404
    # Signing out is a form too.
    assert browser.post("/ui/logout", data={}).status_code == 403


def test_an_expired_session_sends_the_reviewer_to_sign_in_again(stack, browser):
    from protoact.store.db import utcnow
    from protoact.store.sessions.models import ReviewerSession
    from sqlalchemy import update

    sign_in(browser, stack.reviewer_key)
    assert browser.get("/ui/parses").status_code == 200
    with stack.app.state.database.unit_of_work() as uow:  # let time pass for every open session
        uow.session.execute(update(ReviewerSession).where(ReviewerSession.ended_at.is_(None))
                            .values(expires_at=utcnow() - timedelta(seconds=1)))
        uow.commit()
    r = browser.get("/ui/parses?status=failed", follow_redirects=False)
    assert r.status_code == 303
    assert r.headers["location"].startswith("/ui/login?reason=session_expired")
    login = browser.get(r.headers["location"])
    assert "Your session expired" in login.text
    # htmx polls get a redirect instruction instead of a page fragment.
    hx = browser.get("/ui/parses", headers={"HX-Request": "true"})
    assert hx.headers.get("hx-redirect", "").startswith("/ui/login")


def test_parse_page_marks_sentences_and_shows_value_origins(stack, browser):
    built = parse_with_provenance(stack)
    sign_in(browser, stack.reviewer_key)
    page = browser.get(f"/ui/parses/{built['parse_id']}")
    assert page.status_code == 200
    html = page.text
    for status in ("st-mapped", "st-not_procedural", "st-not_understood"):
        assert f'class="sent {status}"' in html
    assert NOT_UNDERSTOOD_REASON in html
    first = built["trace"][0]
    assert f'data-path="{first["path"]}"' in html
    assert f'data-items="{first["path"]}' in html  # the text it came from is addressable
    assert "protocol text: “" in html and "convention: test-defaults" in html and "reviewer note 1" in html


def test_parse_page_without_provenance_says_so(pg_stack):
    stack = pg_stack
    browser = TestClient(stack.app, raise_server_exceptions=False)
    built = parse_with_provenance(stack, provenance=False)
    sign_in(browser, stack.reviewer_key)
    html = browser.get(f"/ui/parses/{built['parse_id']}").text
    assert 'id="no-sentences"' in html and 'id="no-trace"' in html
    assert 'class="pick"' in html  # the outline is still there


def test_bad_input_is_explained_on_the_page_and_stores_nothing(pg_stack, protocol_text):
    stack = pg_stack
    browser = TestClient(stack.app, raise_server_exceptions=False)
    built = parse_with_provenance(stack)
    pid = built["parse_id"]
    sign_in(browser, stack.reviewer_key)
    csrf = csrf_of(browser.get(f"/ui/parses/{pid}").text)

    empty = browser.post(f"/ui/parses/{pid}/notes", data={"notes": "   ", "csrf_token": csrf})
    assert empty.status_code == 422 and "notes are empty" in empty.text and 'role="alert"' in empty.text

    bad_y1 = browser.post(f"/ui/parses/{pid}/y1", data={"y1": "this is not an IR", "csrf_token": csrf})
    assert bad_y1.status_code == 422 and "this is not an IR" in bad_y1.text  # kept in the form
    assert len(_revisions(stack, pid)) == 1

    missing = browser.get(f"/ui/parses/{pid}?rev=7")
    assert missing.status_code == 404 and "has no revision 7" in missing.text
    assert browser.get(f"/ui/parses/{pid}/diff?a=1&b=9").status_code == 404
    assert browser.post(f"/ui/parses/{pid}/revisions/9/revert", data={"csrf_token": csrf}).status_code == 404
    assert browser.get("/ui/parses/not-a-parse").status_code == 404

    # A parse not finished yet: the page says so, and a note is refused with the reason.
    from protoact.store.parses.service import ParseService
    from protoact.store.protocols.service import ProtocolService

    protocol = stack.create_protocol(protocol_text)
    with stack.app.state.database.unit_of_work() as uow:  # queued, and no task sent: it stays queued here
        row = ParseService(uow.session).create(ProtocolService(uow.session).get(protocol["id"]), backend="rules",
                                               enqueue=False)
        uow.commit()
        waiting = str(row.id)
    page = browser.get(f"/ui/parses/{waiting}")
    assert page.status_code == 200 and "<strong>queued</strong>" in page.text and "updates when it finishes" in page.text
    sent = browser.post(f"/ui/parses/{waiting}/notes", data={"notes": "1. Spin longer.", "csrf_token": csrf})
    assert sent.status_code == 409 and "revisions need a succeeded parse" in sent.text
    assert _revisions(stack, waiting) == []


def test_sim_evaluation_page_shows_the_task_table_and_plays_its_videos(pg_stack):
    """The row is recorded by `SimService` as the worker records sim_runner's answer; the videos are
    served by a loopback stand-in for sim_runner's job API and streamed through the page."""
    import threading
    from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

    from protoact.store import outbox
    from protoact.store.db import utcnow
    from protoact.store.sim.service import SimService

    stack = pg_stack
    clip = b"\x00\x00\x00\x18ftypmp42" + bytes(range(256)) * 8
    asked: list[str] = []

    class SimRunnerVideos(BaseHTTPRequestHandler):
        def do_GET(self):
            asked.append(self.path)
            ok = self.path == "/v1/evaluations/job-7/videos/lid_open_ep0_success.mp4"
            self.send_response(200 if ok else 404)
            self.send_header("Content-Type", "video/mp4" if ok else "application/json")
            body = clip if ok else b"{}"
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

        def log_message(self, *args):
            pass

    server = ThreadingHTTPServer(("127.0.0.1", 0), SimRunnerVideos)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    settings = stack.app.state.settings
    before = settings.sim_runner_url
    settings.sim_runner_url = f"http://127.0.0.1:{server.server_address[1]}"
    try:
        with stack.app.state.database.unit_of_work() as uow:
            svc = SimService(uow.session)
            row = svc.create(policy_server_url="http://127.0.0.1:9", tasks=["lid_open", "tube_pickup"], episodes=2,
                             seed=5)
            svc.record_submitted(row, "job-7", poll_in=1)
            table = {"lid_open": {"success": 2, "failure": 0, "error": 0, "episodes": 2, "success_rate": 1.0},
                     "tube_pickup": {"success": 1, "failure": 1, "error": 0, "episodes": 2, "success_rate": 0.5}}
            svc.record_remote(row, {"status": "succeeded", "progress": {"done": 4, "total": 4}, "table": table,
                                    "videos": ["/var/sim/job-7/videos/lid_open_ep0_success.mp4"]},
                              poll_in=1, deadline=utcnow())
            outbox.discard(uow.session)  # no worker involved
            uow.commit()
            sid = str(row.id)
        browser = TestClient(stack.app, raise_server_exceptions=False)
        sign_in(browser, stack.reviewer_key)
        assert sid[:8] in browser.get("/ui/sim").text
        page = browser.get(f"/ui/sim/{sid}")
        assert page.status_code == 200
        assert '<th scope="row">tube_pickup</th><td>1</td><td>1</td><td>0</td><td>2</td>' in page.text
        assert "50.0%" in page.text and "100.0%" in page.text
        src = f"/ui/sim/{sid}/videos/lid_open_ep0_success.mp4"
        assert f'src="{src}"' in page.text and "lid_open, episode 0: success" in page.text
        video = browser.get(src)
        assert video.status_code == 200 and video.headers["content-type"] == "video/mp4" and video.content == clip
        assert browser.get(f"/ui/sim/{sid}/videos/other_ep0_success.mp4").status_code == 404
        assert asked == ["/v1/evaluations/job-7/videos/lid_open_ep0_success.mp4"]  # unknown names never leave
        signed_out = TestClient(stack.app, raise_server_exceptions=False).get(src, follow_redirects=False)
        assert signed_out.status_code == 303
    finally:
        settings.sim_runner_url = before
        server.shutdown()
        server.server_close()


def test_edit_y1_then_compare_the_two_revisions_and_see_problems_at_their_item(pg_stack):
    import uuid

    from protoact.store.parses.models import Revision
    from sqlalchemy import update

    stack = pg_stack
    browser = TestClient(stack.app, raise_server_exceptions=False)
    pid = parse_with_provenance(stack)["parse_id"]
    sign_in(browser, stack.reviewer_key)
    page = browser.get(f"/ui/parses/{pid}")
    y1 = stack.client.get(f"/v1/parses/{pid}", headers=stack.lims).json()["y1"]
    assert "Y0 (ProtoRAG)" in page.text and page.text.count("Use a pipette to aspirate 4 mL of PBS") >= 2
    edited = y1.replace("4 mL of PBS", "6 mL of PBS")
    assert edited != y1
    r = browser.post(f"/ui/parses/{pid}/y1", data={"y1": edited, "comment": "more PBS",
                                                   "csrf_token": csrf_of(page.text)}, follow_redirects=False)
    assert r.status_code == 303 and r.headers["location"] == f"/ui/parses/{pid}?rev=2"
    rev = stack.wait_revision(pid, 2)
    assert rev["kind"] == "edited_y1" and rev["author"] == "reviewer" and rev["notes"] == "more PBS"

    diff = browser.get(f"/ui/parses/{pid}/diff?a=1&b=2")
    assert diff.status_code == 200
    assert '<span class="d-del">-Subtask 2: Use a pipette to aspirate 4 mL of PBS' in diff.text
    assert '<span class="d-add">+Subtask 2: Use a pipette to aspirate 6 mL of PBS' in diff.text
    assert '<span class="d-add">+          &#34;amount&#34;: &#34;6mL&#34;,' in diff.text

    # A validation problem is shown inside the item it points at.
    problem = {"pointer": "/stages/1/subtasks/0/amount", "code": "bad_value", "message": "amount is not a volume"}
    with stack.app.state.database.unit_of_work() as uow:
        uow.session.execute(update(Revision).where(Revision.parse_id == uuid.UUID(pid), Revision.number == 2)
                            .values(validation={"valid": False, "violations": [problem]}))
        uow.commit()
    html = browser.get(f"/ui/parses/{pid}?rev=2").text
    item = html[html.index('id="item-stages-1-subtasks-0"'):html.index('id="item-stages-1-subtasks-1"')]
    assert "amount: amount is not a volume" in item
    refused = browser.post(f"/ui/parses/{pid}/revisions/2/approve", data={"csrf_token": csrf_of(html)})
    assert refused.status_code == 409 and "1 validation problem" in refused.text


def test_failed_sign_ins_count_against_the_same_limit_as_rest(pg_stack):
    from protoact_api.app import create_app

    stack = pg_stack
    app = create_app(stack.api_settings(rate_limit_auth_failures_per_ip="3/minute", rate_limit_storage_url="memory://"))
    browser = TestClient(app, raise_server_exceptions=False)
    for _ in range(3):
        assert sign_in(browser, "pak_wrong-key").status_code == 401
    refused = sign_in(browser, stack.reviewer_key)  # even the right key, until the window passes
    assert refused.status_code == 429 and int(refused.headers["retry-after"]) >= 1
    assert "Too many failed sign-ins" in refused.text
    rest = browser.get("/v1/protocols", headers={"Authorization": "Bearer pak_wrong-again"})
    assert rest.status_code == 429  # one budget for the pages and the REST gate
