"""Action program execution and the evaluation job service used by the main API."""

import time

import httpx
import pytest
from protoact_sim.errors import ProgramError
from protoact_sim.jobs import create_app
from protoact_sim.program import execute_program
from sim_helpers import ThreadServer, cli

PROGRAM = {"stages": [
    {"monitor": [{"type": "resource_ready", "prepare": "15 mL tube, centrifuge, petri dish"}],
     "subtasks": [
         {"action": "take_out_incubator", "object": "60 mm petri dish"},
         {"action": "aspirate", "object": "medium", "amount": "2mL"},
         {"action": "put_into_centrifuge", "object": "15 mL centrifuge tube"},
         {"action": "set_centrifuge", "force": "300g", "time": "5min"},
         {"action": "start_device", "device": "centrifuge"},
         {"action": "take_out_centrifuge", "object": "15 mL centrifuge tube"},
         {"action": "put_into_incubator", "object": "96-well plate"},
         {"action": "start_device", "device": "water bath"}]}]}


def test_program_report_physical_symbolic_unsupported_and_substitutions():
    rep = execute_program(PROGRAM, seed=0)
    got = [(s["action"], s["mode"], s["status"]) for s in rep["steps"]]
    assert got == [("take_out_incubator", "physical", "succeeded"), ("aspirate", "physical", "succeeded"),
                   ("put_into_centrifuge", "physical", "succeeded"), ("set_centrifuge", "symbolic", "succeeded"),
                   ("start_device", "physical", "succeeded"), ("take_out_centrifuge", "physical", "succeeded"),
                   ("put_into_incubator", "physical", "succeeded"), ("start_device", "unsupported", "unsupported")]
    cent = rep["steps"][2]
    assert [r["skill"] for r in cent["results"]] == ["lid_open", "tube_to_rotor", "lid_close"]
    start = rep["steps"][4]["results"][0]
    assert start["skill"] == "press_centrifuge_button" and start["rotor_turns"] >= 1
    assert "300g" in start["detail"]  # the recorded settings are reported with the run
    assert rep["steps"][6]["substitution"] == {"program": "96-well plate", "scene": "60 mm petri dish"}
    assert "substitution" not in rep["steps"][0]
    assert "water bath" in rep["steps"][7]["detail"]
    assert rep["steps"][1]["substitution"] == {"program": "medium", "scene": "reagent reservoir"}
    assert rep["steps"][1]["results"][-1] == {"skill": "pipette_return", "succeeded": True}  # before the centrifuge
    assert (rep["physical"], rep["symbolic"], rep["unsupported"], rep["physical_succeeded"]) == (6, 1, 1, 6)


def test_precondition_failures_are_reported_and_the_program_goes_on():
    prog = {"stages": [{"monitor": [], "subtasks": [
        {"action": "put_into_incubator", "object": "60 mm dish"},      # the dish is already inside
        {"action": "take_out_centrifuge", "object": "15 mL tube"},     # the tube is in the rack
        {"action": "start_device", "device": "incubator"}]}]}
    rep = execute_program(prog)
    assert [s["status"] for s in rep["steps"]] == ["failed", "succeeded", "succeeded"]
    assert "not on the bench" in rep["steps"][0]["detail"]
    assert "already in the rack" in rep["steps"][1]["results"][1]["detail"]


def test_the_centrifuge_will_not_start_with_its_lid_open():
    from protoact_sim.program import Scene

    scene = Scene(seed=2)
    try:
        assert scene.run_skill("lid_open")["succeeded"]
        res = scene.run_skill("press_centrifuge_button")
    finally:
        scene.close()
    assert res["succeeded"] is False and "lid open" in res["detail"]


@pytest.mark.parametrize("bad", [{}, {"stages": "x"}, {"stages": [{"subtasks": [{"object": "x"}]}]}])
def test_malformed_program(bad):
    with pytest.raises(ProgramError):
        execute_program(bad)


@pytest.fixture(scope="module")
def runner(tmp_path_factory):
    with ThreadServer(create_app(str(tmp_path_factory.mktemp("jobs")))) as srv:
        yield srv


def poll(url, timeout=240):
    t0 = time.time()
    while time.time() - t0 < timeout:
        doc = httpx.get(url).json()
        if doc["status"] in ("succeeded", "failed"):
            return doc
        time.sleep(0.5)
    raise AssertionError(f"job did not finish: {doc}")


def test_evaluation_job_contract(runner, scripted_server):
    assert httpx.get(runner.url + "/healthz").json() == {"status": "ok"}
    r = httpx.post(runner.url + "/v1/evaluations", json={
        "policy_server_url": scripted_server.url, "tasks": ["lid_open", "dish_takeout"], "episodes": 2, "seed": 7})
    assert r.status_code == 202, r.text
    job = r.json()
    assert job["status"] in ("queued", "running") and job["progress"]["total"] == 4
    assert r.headers["location"] == f"/v1/evaluations/{job['id']}"
    doc = poll(runner.url + f"/v1/evaluations/{job['id']}")
    assert doc["status"] == "succeeded", doc
    assert doc["progress"] == {"done": 4, "total": 4}
    for t in ("lid_open", "dish_takeout"):
        assert doc["table"][t] == {"success": 2, "failure": 0, "error": 0, "episodes": 2, "success_rate": 1.0}


def test_evaluation_job_records_videos_and_serves_them(runner, scripted_server):
    r = httpx.post(runner.url + "/v1/evaluations", json={
        "policy_server_url": scripted_server.url, "tasks": ["lid_open"], "episodes": 1, "seed": 3,
        "videos_per_task": 1})
    doc = poll(runner.url + f"/v1/evaluations/{r.json()['id']}")
    assert doc["status"] == "succeeded", doc
    assert len(doc["videos"]) == 1 and doc["videos"][0].startswith("lid_open_ep0_success.")
    video = httpx.get(runner.url + f"/v1/evaluations/{doc['id']}/videos/{doc['videos'][0]}")
    assert video.status_code == 200 and video.headers["content-type"] in ("video/mp4", "image/gif")
    assert len(video.content) > 1000
    for name in ("other.mp4", "..%2F" + doc["id"] + ".json"):
        missing = httpx.get(runner.url + f"/v1/evaluations/{doc['id']}/videos/{name}")
        assert missing.status_code == 404


def test_evaluation_job_bad_input(runner):
    r = httpx.post(runner.url + "/v1/evaluations", json={"policy_server_url": "http://127.0.0.1:9", "tasks": ["x"]})
    assert r.status_code == 422 and r.headers["content-type"] == "application/problem+json"
    assert "unknown task" in r.json()["detail"]
    r = httpx.post(runner.url + "/v1/evaluations", json={"policy_server_url": "not a url", "episodes": 0})
    assert r.status_code == 422 and "episodes" in r.json()["detail"]
    r = httpx.get(runner.url + "/v1/evaluations/nope")
    assert r.status_code == 404 and r.json()["title"] == "Not found"


@pytest.mark.parametrize("url", ["http://169.254.169.254/latest", "http://user:pw@127.0.0.1:9", "http://[fe80::1]:80",
                                 "http://0.0.0.0:9", "http://metadata.google.internal/"])
def test_evaluation_job_refuses_policy_urls_no_policy_server_has(runner, url):
    # No name here is resolved: metadata names are refused by name, the rest are literals.
    r = httpx.post(runner.url + "/v1/evaluations", json={"policy_server_url": url, "episodes": 1})
    assert r.status_code == 422, r.text
    assert r.json()["code"] == "policy_url_refused"


def test_policy_allowlist_names_what_may_be_reached(monkeypatch):
    from protoact_sim.outbound import PolicyUrlRefused, check_policy_url

    check_policy_url("http://127.0.0.1:8100", "127.0.0.0/8")
    check_policy_url("http://10.1.2.3:8100", "")  # private addresses are allowed by default (a lab's GPU box)
    with pytest.raises(PolicyUrlRefused, match="allowlist"):
        check_policy_url("http://10.1.2.3:8100", "127.0.0.0/8")
    with pytest.raises(PolicyUrlRefused, match="allowlist"):
        check_policy_url("http://2130706433:8100", "10.0.0.0/8")  # decimal spelling of 127.0.0.1
    resolved = []
    monkeypatch.setattr("socket.getaddrinfo", lambda *a, **k: resolved.append(a) or [])
    with pytest.raises(PolicyUrlRefused, match="not in the allowlist"):
        check_policy_url("http://policy.example.org:8100", "127.0.0.1,*.lab.internal")
    assert resolved == []  # a name the allowlist does not list is refused before any lookup


def test_evaluation_job_with_server_down_fails_clearly(runner):
    r = httpx.post(runner.url + "/v1/evaluations", json={"policy_server_url": "http://127.0.0.1:9", "episodes": 1})
    doc = poll(runner.url + f"/v1/evaluations/{r.json()['id']}")
    assert doc["status"] == "failed" and "unreachable" in doc["error"]


def test_program_endpoint(runner):
    prog = {"stages": [{"monitor": [], "subtasks": [{"action": "shake", "object": "flask"},
                                                    {"action": "take_out_incubator", "object": "petri dish"}]}]}
    r = httpx.post(runner.url + "/v1/programs/execute", json={"program": prog, "seed": 1}, timeout=120)
    assert r.status_code == 200
    rep = r.json()
    assert [(s["mode"], s["status"]) for s in rep["steps"]] == [("physical", "failed"), ("physical", "succeeded")]
    assert "not on the bench" in rep["steps"][0]["detail"]  # the dish starts in the incubator
    assert rep["steps"][1]["substitution"]["scene"] == "60 mm petri dish"  # "petri dish" does not say 60 mm
    r = httpx.post(runner.url + "/v1/programs/execute", json={"program": {"stages": 3}})
    assert r.status_code == 422 and "stages" in r.json()["detail"]


def test_cli_errors_are_one_line(tmp_path):
    r = cli("demo", "--task", "make_coffee", "--episodes", "1", "--out", str(tmp_path / "d"))
    assert r.returncode == 2 and r.stderr.strip().startswith("error: unknown task 'make_coffee'")
    r = cli("eval", "--server", "http://127.0.0.1:9", "--task", "lid_open", "--episodes", "1")
    assert r.returncode == 2 and "unreachable" in r.stderr
    r = cli("eval", "--server", "http://127.0.0.1:9", "--task", "nope", "--episodes", "1")
    assert r.returncode == 2 and "unknown task" in r.stderr
