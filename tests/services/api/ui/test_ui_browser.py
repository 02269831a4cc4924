"""The reviewer pages in a real headless Chromium (Debian's, driven by Playwright) against the real
app served by uvicorn on a loopback port, with the real worker: sign in, open a parse, select a
subtask and see its sentence highlighted, send a note and see the new revision with its outcome,
approve it and fetch the approved program over REST, sign out and be refused."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest
from provenance_rows import PROTOCOL, parse_with_provenance

CHROMIUM = Path("/usr/bin/chromium")
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]


@pytest.fixture(scope="module")
def chromium():
    if not CHROMIUM.exists():
        pytest.skip(f"Debian's chromium is not installed at {CHROMIUM} (scripts/setup_services.sh installs it)")
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed (dev extra)")
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=FLAGS)
        yield browser
        browser.close()


@pytest.fixture
def page(chromium, live_server):
    context = chromium.new_context(viewport={"width": 1280, "height": 900}, base_url=live_server.url)
    # Nothing may leave the machine: any request to another host fails the test.
    strays: list[str] = []

    def guard(route):
        if route.request.url.startswith(live_server.url):
            route.continue_()
        else:
            strays.append(route.request.url)
            route.abort()

    context.route("**/*", guard)
    pg = context.new_page()
    pg.set_default_timeout(20_000)
    yield pg
    context.close()
    assert strays == [], f"the page tried to reach other hosts: {strays}"


def _save_small_png(png: bytes, path: str) -> None:
    import io

    from PIL import Image

    Image.open(io.BytesIO(png)).convert("RGB").quantize(colors=96).save(path, optimize=True)


def _sign_in(page, key: str) -> None:
    page.goto("/ui/login")
    page.get_by_label("API key (reviewer or admin scope)").fill(key)
    page.get_by_role("button", name="Sign in").click()
    page.wait_for_url(re.compile(r"/ui/parses"))


def test_review_a_parse_end_to_end_in_a_browser(page, sqlite_stack):
    stack = sqlite_stack
    built = parse_with_provenance(stack)
    pid = built["parse_id"]
    _sign_in(page, stack.reviewer_key)
    assert page.get_by_text("Signed in as").is_visible()

    # The parse list finds it by the protocol's external id, then the parse page opens.
    external_id = stack.client.get(f"/v1/protocols/{built['protocol_id']}", headers=stack.lims).json()["external_id"]
    page.get_by_label("Protocol title or external id").fill(external_id)
    page.get_by_role("button", name="Filter").click()
    page.get_by_role("link", name=pid[:8]).click()
    page.wait_for_url(re.compile(rf"/ui/parses/{pid}"))
    assert page.locator(".sent.st-not_understood").count() == 1

    # Select a subtask: the text it came from is highlighted, its sentence too, and its origins open.
    entry = max((t for t in built["trace"] if "/subtasks/" in t["path"] and t["source"]),
                key=lambda t: len({v["origin"] for v in t["values"].values()}))  # the most kinds of origin
    start, end = entry["source"][0]
    button = page.locator(f'button.pick[data-path="{entry["path"]}"]')
    button.click()
    assert button.get_attribute("aria-pressed") == "true"
    highlighted = "".join(page.locator(".seg.hl").all_inner_texts())
    assert highlighted == PROTOCOL[start:end]
    value_spans = sorted(tuple(v["span"]) for v in entry["values"].values() if v["origin"] == "text")
    assert value_spans, "the chosen subtask should have a value read from the text"
    assert page.locator(".seg.hl-value").all_inner_texts() == [PROTOCOL[a:b] for a, b in value_spans]
    sentence = next(i for i, s in enumerate(built["sentences"], start=1) if entry["path"] in s["items"])
    assert "hl-sent" in page.locator(f"#sent-{sentence}").get_attribute("class")
    assert page.locator(f"#item{entry['path'].replace('/', '-')}-origins").get_attribute("open") is not None
    shot = os.environ.get("PROTOACT_UI_SCREENSHOT")
    if shot:  # README picture: PROTOACT_UI_SCREENSHOT=docs/ui-parse-page.png pytest ...
        _save_small_png(page.screenshot(full_page=False), shot)

    # Keyboard alone: Tab to another subtask and press Enter.
    other = page.locator("button.pick").nth(3)
    other.focus()
    page.keyboard.press("Enter")
    assert other.get_attribute("aria-pressed") == "true" and button.get_attribute("aria-pressed") == "false"

    # A note through the form: the page follows the new revision until it has its outcome.
    page.get_by_label("Notes, one per line and numbered (1. … 2. …)").fill("1. Spin the tube at 300 g for 6 min.")
    page.get_by_role("button", name="Send notes").click()
    page.wait_for_url(re.compile(r"\?rev=2$"))
    page.locator(".outcome").first.wait_for(timeout=60_000)  # htmx reloads the page once it finished
    outcome = page.locator(".outcome .badge").first.inner_text()
    rest = stack.client.get(f"/v1/parses/{pid}/revisions/2", headers=stack.reviewer).json()
    assert rest["status"] == "succeeded" and rest["kind"] == "review_notes"
    assert outcome == rest["note_outcomes"][0]["outcome"].replace("_", " ")

    # Approve revision 2; the LIMS fetches the approved program over REST.
    page.get_by_role("button", name="Approve revision 2").click()
    page.wait_for_url(re.compile(r"\?rev=2$"))
    assert "revision 2, by reviewer" in page.locator(".approved").first.inner_text()
    approved = stack.client.get(f"/v1/parses/{pid}/program", params={"approved": "true"}, headers=stack.lims)
    assert approved.status_code == 200 and approved.headers["X-ProtoAct-Revision"] == "2"
    assert approved.json() == rest["program"]
    assert approved.headers["X-ProtoAct-Approved-By"] == "reviewer"

    # Revert to revision 1 from the revisions table: a new revision 3, nothing deleted.
    page.get_by_role("button", name="Revert to revision 1").click()
    page.wait_for_url(re.compile(r"\?rev=3$"))
    revs = stack.client.get(f"/v1/parses/{pid}/revisions", headers=stack.reviewer).json()
    assert [(r["number"], r["kind"]) for r in revs] == [(1, "pipeline"), (2, "review_notes"), (3, "revert")]
    assert revs[2]["program"] == revs[0]["program"] and revs[2]["base_number"] == 1

    # Sign out: the pages refuse access until the reviewer signs in again.
    page.get_by_role("button", name="Sign out").click()
    page.wait_for_url(re.compile(r"/ui/login\?reason=signed_out"))
    page.goto(f"/ui/parses/{pid}")
    assert "/ui/login" in page.url and page.get_by_text("Sign in to continue.").is_visible()


def test_phone_width_pages_fit_and_every_control_has_a_label(chromium, live_server, sqlite_stack):
    stack = sqlite_stack
    built = parse_with_provenance(stack)
    context = chromium.new_context(viewport={"width": 390, "height": 844}, base_url=live_server.url,
                                   is_mobile=True, has_touch=True)
    page = context.new_page()
    try:
        _sign_in(page, stack.reviewer_key)
        for url in ("/ui/parses", "/ui/protocols", "/ui/batches", "/ui/sim", f"/ui/parses/{built['parse_id']}"):
            page.goto(url)
            overflow = page.evaluate("document.documentElement.scrollWidth - window.innerWidth")
            assert overflow <= 1, f"{url} is {overflow}px wider than a phone screen"
            unlabelled = page.evaluate("""() => [...document.querySelectorAll(
                'input:not([type=hidden]), select, textarea, button')].filter(el => {
                  const name = (el.labels && el.labels.length) || el.getAttribute('aria-label')
                    || el.getAttribute('aria-labelledby') || (el.tagName === 'BUTTON' && el.textContent.trim());
                  return !name; }).map(el => el.outerHTML.slice(0, 80))""")
            assert unlabelled == [], f"{url}: controls without a label: {unlabelled}"
    finally:
        context.close()


def test_batch_progress_updates_live_without_reloading(page, sqlite_stack):
    from protoact.store import outbox
    from protoact.store.batches.service import BatchService

    stack = sqlite_stack
    items = [{"external_id": f"ui-batch-{i}", "title": f"Batch item {i}",
              "text": f"Rinse the flask with {i + 2} mL PBS. Spin the tube at {200 + 10 * i} g for 5 min."}
             for i in range(6)]
    with stack.app.state.database.unit_of_work() as uow:  # submitted, but its tasks held back for now
        batch = BatchService(uow.session).create(items, backend="rules", options={"use_rag": False}, notes=None,
                                                 name="live-progress", max_bytes=100_000)
        held = outbox.take(uow.session)
        uow.commit()
        batch_id = str(batch.id)
    _sign_in(page, stack.reviewer_key)
    page.goto(f"/ui/batches/{batch_id}")
    assert page.get_by_text("0 of 6 finished (updates live)").is_visible()
    page.evaluate("window.__sameDocument = true")
    for task in held:  # now the worker gets them, while the page is open
        stack.app.state.queue.dispatch(task)
    page.get_by_text("6 of 6 finished — done").wait_for(timeout=60_000)
    assert page.evaluate("window.__sameDocument === true")  # updated in place, not reloaded
    assert page.locator('[data-count="succeeded"]').inner_text() == "6"
    page.get_by_role("link", name="The parses of this batch").click()
    assert page.locator("table.list tbody tr").count() == 6


def test_a_reviewer_of_another_tenant_sees_nothing(page, sqlite_stack):
    stack = sqlite_stack
    built = parse_with_provenance(stack)
    pid, protocol_id = built["parse_id"], built["protocol_id"]
    other = stack.new_tenant()["user"]  # lims + reviewer, in a tenant of its own
    _sign_in(page, other)
    for url in ("/ui/parses", "/ui/protocols", "/ui/batches", "/ui/sim"):
        page.goto(url)
        assert pid[:8] not in page.content() and protocol_id[:8] not in page.content()
        assert page.locator("table.list tbody tr a").count() == 0, url
    for url in (f"/ui/parses/{pid}", f"/ui/protocols/{protocol_id}", f"/ui/parses/{pid}/diff?a=1&b=1"):
        response = page.goto(url)
        assert response.status == 404 and "Not found" in page.locator("h1").inner_text(), url
    # A form posted at the other tenant's parse stores nothing either.
    csrf = page.locator('input[name="csrf_token"]').first.get_attribute("value")
    posted = page.request.post(f"/ui/parses/{pid}/notes", form={"notes": "1. Spin longer.", "csrf_token": csrf})
    assert posted.status == 404
    revisions = stack.client.get(f"/v1/parses/{pid}/revisions", headers=stack.reviewer).json()
    assert [r["number"] for r in revisions] == [1]
