"""Service benchmark on this machine (2 cores): HTTP throughput/latency of the API next to a bare
FastAPI endpoint in the same run, a batch through Celery + Redis next to an in-process loop over
the same pipeline (queue overhead as a ratio), and recovery: kill -9 of the worker, then of Redis,
in the middle of a batch (time until every lost stage was re-sent, and until the batch is done).

    .venv/bin/python benchmarks/service/bench_api.py [--seconds 8] [--concurrency 16] [--batch 1000]
                     [--kill-batch 200] [--db postgresql|sqlite|both] [--only all|http|batch|recovery]
                     [--json out.json]

The API runs as deployed: tenancy, the Redis rate limiter (limits set high enough not to refuse
the load, but every request is counted), the API key checked before the body, outside
development mode. Everything runs on loopback: a private PostgreSQL, redis-server (AOF) and Chroma
server (the test suite's helpers in tests/services/service_servers.py), uvicorn processes for the
API and the bare app, a real `celery worker`. The load generator (httpx, asyncio) runs in this
process and shares the 2 cores, so absolute numbers are a floor; the ratios are what the targets
are about.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
import uuid
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "tests" / "services"))

from service_servers import Chroma, Postgres, Redis, Worker, alembic_config, free_port, wait_for  # noqa: E402

CALLBACK_SECRET = "whsec_YmVuY2htYXJrLW9ubHktY2FsbGJhY2stc2VjcmV0LXByb3RvYWN0"

BARE_APP = '''
from fastapi import FastAPI
from pydantic import BaseModel

app = FastAPI()

class Item(BaseModel):
    external_id: str
    title: str
    text: str
    metadata: dict = {}

@app.get("/bare/{item_id}")
def bare_get(item_id: str):
    return {"id": item_id, "status": "succeeded"}

@app.post("/bare", status_code=201)
def bare_post(item: Item):
    return {"id": item.external_id, "title": item.title}
'''


def start_uvicorn(target: str, port: int, env: dict[str, str], factory: bool, log: Path) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "uvicorn", target, "--host", "127.0.0.1", "--port", str(port), "--no-access-log",
           "--log-level", "warning"]
    if factory:
        cmd.append("--factory")
    proc = subprocess.Popen(cmd, env=env, cwd=env.get("BENCH_CWD", str(REPO)), stdout=open(log, "wb"),  # noqa: SIM115
                            stderr=subprocess.STDOUT, start_new_session=True)
    import httpx

    wait_for(lambda: httpx.get(f"http://127.0.0.1:{port}/docs", timeout=2).status_code == 200, 60, target)
    return proc


async def load(url: str, *, method: str, seconds: float, concurrency: int, headers: dict[str, str],
               body_fn=None) -> dict[str, float]:
    import httpx

    latencies: list[float] = []
    errors = 0
    stop_at = time.perf_counter() + seconds
    limits = httpx.Limits(max_connections=concurrency, max_keepalive_connections=concurrency)
    async with httpx.AsyncClient(limits=limits, timeout=30, headers=headers) as client:
        async def one_worker():
            nonlocal errors
            while time.perf_counter() < stop_at:
                t0 = time.perf_counter()
                if method == "GET":
                    r = await client.get(url)
                else:
                    r = await client.post(url, json=body_fn())
                latencies.append(time.perf_counter() - t0)
                if r.status_code >= 400:
                    errors += 1

        # warm-up
        for _ in range(50):
            await (client.get(url) if method == "GET" else client.post(url, json=body_fn()))
        t0 = time.perf_counter()
        await asyncio.gather(*(one_worker() for _ in range(concurrency)))
        elapsed = time.perf_counter() - t0
    latencies.sort()
    q = statistics.quantiles(latencies, n=100)
    return {"requests": len(latencies), "errors": errors, "rps": len(latencies) / elapsed,
            "p50_ms": q[49] * 1000, "p99_ms": q[98] * 1000}


def wait_batch(client, batch_id: str, timeout: float) -> dict:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        body = client.get(f"/v1/batches/{batch_id}", params={"results": "false"}).json()
        if body["done"]:
            return client.get(f"/v1/batches/{batch_id}").json()
        time.sleep(0.25)
    raise TimeoutError(f"batch {batch_id} not done: {body['counts']}")


def in_process_loop(texts: list[str], db_url: str) -> dict[str, float]:
    """The same pipeline and the same SQL records as the worker, one after the other in this process."""
    from protoact.ir import write_ir
    from protoact.pipeline import act_schema, proto_rag
    from protoact.pipeline.backends import get_backend
    from protoact.store.db import Database
    from protoact.store.parses.service import ParseService
    from protoact.store.protocols.service import ProtocolService

    backend = get_backend("rules")
    t0 = time.perf_counter()
    for text in texts:
        rag = proto_rag(text, backend=backend)
        act_schema(rag.y0, backend=backend)
    pipeline_only = time.perf_counter() - t0

    db = Database(db_url)
    t0 = time.perf_counter()
    for i, text in enumerate(texts):
        with db.unit_of_work(dispatch=lambda task: None) as uow:
            p, _ = ProtocolService(uow.session).create(external_id=f"inproc-{uuid.uuid4().hex}", title=str(i),
                                                       text=text, metadata={}, callback_url=None, max_bytes=10**6)
            parse = ParseService(uow.session).create(p, backend="rules", enqueue=False)
            uow.commit()
        for stage in ("proto_rag", "act_schema"):
            with db.unit_of_work(dispatch=lambda task: None) as uow:
                svc = ParseService(uow.session)
                job = svc.claim(parse.id, stage)
                uow.commit()
            if stage == "proto_rag":
                res = proto_rag(job.protocol_text, backend=backend)
                with db.unit_of_work(dispatch=lambda task: None) as uow:
                    ParseService(uow.session).record_rag(job, res.to_dict(), backend.model)
                    uow.commit()
                y0 = res.y0
            else:
                res = act_schema(y0, backend=backend)
                with db.unit_of_work(dispatch=lambda task: None) as uow:
                    ParseService(uow.session).record_schema(job, res.to_dict(), write_ir(y0))
                    uow.commit()
    with_store = time.perf_counter() - t0
    db.dispose()
    return {"pipeline_only_s": pipeline_only, "pipeline_and_store_s": with_store}


def http_round(api_port: int, bare_port: int, parse_id: str, texts: list[str], hdr: dict[str, str],
               args: argparse.Namespace) -> dict:
    post_body = lambda: {"external_id": uuid.uuid4().hex, "title": "bench", "text": texts[0]}  # noqa: E731
    cases = {
        "bare_get": (f"http://127.0.0.1:{bare_port}/bare/{parse_id}", "GET"),
        "api_get_parse": (f"http://127.0.0.1:{api_port}/v1/parses/{parse_id}", "GET"),
        "bare_post": (f"http://127.0.0.1:{bare_port}/bare", "POST"),
        "api_post_protocol": (f"http://127.0.0.1:{api_port}/v1/protocols", "POST"),
    }
    runs: dict[str, list[dict[str, float]]] = {k: [] for k in cases}
    for _ in range(args.rounds):
        for name, (url, method) in cases.items():  # interleaved, so background load hits both alike
            runs[name].append(asyncio.run(load(url, method=method, seconds=args.seconds / args.rounds,
                                               concurrency=args.concurrency, headers=hdr, body_fn=post_body)))
    http: dict = {}
    for name, rs in runs.items():
        http[name] = {"rps": statistics.median(r["rps"] for r in rs),
                      "p50_ms": statistics.median(r["p50_ms"] for r in rs),
                      "p99_ms": statistics.median(r["p99_ms"] for r in rs),
                      "requests": sum(r["requests"] for r in rs), "errors": sum(r["errors"] for r in rs),
                      "rounds_rps": [round(r["rps"]) for r in rs]}
    http["ratio_get_vs_bare"] = http["api_get_parse"]["rps"] / http["bare_get"]["rps"]
    http["ratio_post_vs_bare"] = http["api_post_protocol"]["rps"] / http["bare_post"]["rps"]
    for name, r in http.items():
        if isinstance(r, dict):
            print(f"  {name:20s} {r['rps']:8.0f} req/s  p50 {r['p50_ms']:6.1f} ms  p99 {r['p99_ms']:6.1f} ms"
                  f"  ({r['requests']} requests, {r['errors']} errors, rounds {r['rounds_rps']})")
    print(f"  GET /v1/parses/{{id}} vs bare: {http['ratio_get_vs_bare']:.2f}x;"
          f" POST /v1/protocols vs bare: {http['ratio_post_vs_bare']:.2f}x (target >= 0.6)")
    return http


def batch_round(api, db_url: str, texts: list[str], n: int, worker_concurrency: int) -> dict:
    batch_texts = [texts[i % len(texts)] + f"\n(run {i})" for i in range(n)]
    items = [{"external_id": f"batch-{uuid.uuid4().hex}", "title": str(i), "text": t} for i, t in enumerate(batch_texts)]
    # The machine is shared: run the in-process baseline before and after, and take the mean.
    before = in_process_loop(batch_texts, db_url)
    t0 = time.perf_counter()
    r = api.post("/v1/batches", json={"items": items, "options": {"use_rag": False}})
    r.raise_for_status()
    submit_s = time.perf_counter() - t0
    body = wait_batch(api, r.json()["id"], timeout=1800)
    celery_s = time.perf_counter() - t0
    assert body["counts"]["succeeded"] == n, body["counts"]
    after = in_process_loop(batch_texts, db_url)
    inproc = {k: (before[k] + after[k]) / 2 for k in before}
    inproc["runs"] = {"before": before, "after": after}
    out = {"items": n, "worker_concurrency": worker_concurrency, "celery_wall_s": celery_s, "submit_s": submit_s,
           "in_process": inproc, "overhead_vs_pipeline_only": celery_s / inproc["pipeline_only_s"] - 1,
           "overhead_vs_pipeline_and_store": celery_s / inproc["pipeline_and_store_s"] - 1}
    print(f"  batch of {n}: Celery+Redis ({worker_concurrency} worker processes) {celery_s:.1f}s "
          f"(submit {submit_s:.1f}s); in-process: pipeline only {inproc['pipeline_only_s']:.1f}s, "
          f"pipeline + same SQL records {inproc['pipeline_and_store_s']:.1f}s; overhead "
          f"{out['overhead_vs_pipeline_and_store'] * 100:+.0f}% vs pipeline+store")
    return out


def _counts(api, bid: str) -> dict:
    return api.get(f"/v1/batches/{bid}", params={"results": "false"}).json()["counts"]


def _last_swept_after(db_url: str, parse_ids: list[str], since: float) -> float | None:
    from protoact.store.db import Database
    from protoact.store.parses.models import JobEvent
    from sqlalchemy import func, select

    db = Database(db_url)
    try:
        with db.unit_of_work() as uow:
            last = uow.session.scalar(select(func.max(JobEvent.created_at)).where(
                JobEvent.parse_id.in_([uuid.UUID(p) for p in parse_ids]), JobEvent.kind == "swept"))
    finally:
        db.dispose()
    return None if last is None else last.timestamp() - since


def recovery_round(api, db_url: str, worker: Worker, redis: Redis, texts: list[str], n: int) -> dict:
    """kill -9 of the worker (restarted at once, as a supervisor would), then of Redis (restarted at
    once on its AOF), each a quarter into a batch of n."""
    out: dict = {}
    for what in ("worker", "redis"):
        items = [{"external_id": f"kill-{uuid.uuid4().hex}", "title": str(i), "text": texts[i % len(texts)]}
                 for i in range(n)]
        bid = api.post("/v1/batches", json={"items": items, "options": {"use_rag": False}}).json()["id"]
        wait_for(lambda b=bid: _counts(api, b)["succeeded"] >= n // 4, 600, "progress before the kill", interval=0.05)
        at_kill = _counts(api, bid)
        t_kill = time.time()
        if what == "worker":
            worker.kill9()
            worker.start()
        else:
            redis.kill9()
            redis.start()
        restarted_s = time.time() - t_kill
        # Back to work: the first item finished after the restart.
        wait_for(lambda b=bid, k=at_kill: _counts(api, b)["succeeded"] > k["succeeded"] + 2, 600,
                 "progress after the kill", interval=0.1)
        progress_s = time.time() - t_kill
        body = wait_batch(api, bid, timeout=900)
        done_s = time.time() - t_kill
        parse_ids = [x["parse_id"] for x in body["results"]]
        resent_s = _last_swept_after(db_url, parse_ids, t_kill)
        lost = n - body["counts"]["succeeded"] - body["counts"]["failed"]
        twice = sum(1 for x in body["results"] if x["revision"] != 1)
        out[what] = {"items": n, "at_kill": at_kill, "restart_s": restarted_s, "progress_again_s": progress_s,
                     "last_resent_by_sweep_s": resent_s, "batch_done_after_kill_s": done_s,
                     "counts": body["counts"], "lost": lost, "items_without_exactly_revision_1": twice}
        print(f"  kill -9 {what} at {at_kill['succeeded']}/{n}: restarted in {restarted_s:.1f}s, progressing again "
              f"after {progress_s:.1f}s, last lost stage re-sent by the sweep after "
              f"{'-' if resent_s is None else f'{resent_s:.1f}s'}, batch done {done_s:.1f}s after the kill; "
              f"{body['counts']}; lost {lost}")
    return out


def run_db(kind: str, args: argparse.Namespace) -> dict:
    import httpx

    tmp = Path(tempfile.mkdtemp(prefix=f"protoact-bench-{kind}-"))
    redis = Redis(appendonly=True).start()
    chroma = Chroma(tmp).start()
    pg = Postgres().start() if kind == "postgresql" else None
    db_url = pg.create_database("bench") if pg else f"sqlite:///{tmp / 'bench.db'}"
    from alembic import command

    command.upgrade(alembic_config(db_url), "head")
    admin_key = "pak_bench_" + uuid.uuid4().hex
    limit = "10000000/minute"  # counted on every request, never reached
    env = {**os.environ, "PROTOACT_DATABASE_URL": db_url, "PROTOACT_BROKER_URL": redis.url(0),
           "PROTOACT_KB_URL": chroma.url, "PROTOACT_BOOTSTRAP_ADMIN_KEY": admin_key,
           "PROTOACT_CALLBACK_SECRET": CALLBACK_SECRET, "PROTOACT_OUTBOUND_ALLOW": '["127.0.0.0/8"]',
           "PROTOACT_RATE_LIMIT_PER_IP": limit, "PROTOACT_RATE_LIMIT_PER_KEY": limit, "PYTHONPATH": str(REPO)}
    (tmp / "bare_app.py").write_text(BARE_APP)
    results: dict = {"db": kind, "cores": os.cpu_count(), "concurrency": args.concurrency}
    procs: list[subprocess.Popen] = []
    worker = Worker(env, name=f"bench-{kind}", concurrency=args.worker_concurrency, loglevel="warning")
    print(f"== {kind}")
    try:
        api_port, bare_port = free_port(), free_port()
        procs.append(start_uvicorn("protoact_api.app:app_factory", api_port, env, True, tmp / "api.log"))
        procs.append(start_uvicorn("bare_app:app", bare_port, {**env, "BENCH_CWD": str(tmp), "PYTHONPATH": str(tmp)},
                                   False, tmp / "bare.log"))
        worker.start()
        api = httpx.Client(base_url=f"http://127.0.0.1:{api_port}", headers={"Authorization": f"Bearer {admin_key}"},
                           timeout=120)
        texts = [p.read_text() for p in sorted((REPO / "examples").glob("*/original_protocol.txt"))]
        proto = api.post("/v1/protocols", json={"external_id": "bench", "title": "b", "text": texts[0]}).json()
        parse_id = api.post(f"/v1/protocols/{proto['id']}/parses", json={"backend": "rules"}).json()["id"]
        wait_for(lambda: api.get(f"/v1/parses/{parse_id}").json()["status"] == "succeeded", 120, "first parse")
        hdr = {"Authorization": f"Bearer {admin_key}"}
        if args.only in ("all", "http"):
            results["http"] = http_round(api_port, bare_port, parse_id, texts, hdr, args)
        if args.only in ("all", "batch") and args.batch:
            results["batch"] = batch_round(api, db_url, texts, args.batch, args.worker_concurrency)
        if args.only in ("all", "recovery") and args.kill_batch:
            results["recovery"] = recovery_round(api, db_url, worker, redis, texts, args.kill_batch)
    finally:
        worker.stop()
        for p in procs:
            p.terminate()
            p.wait(10)
        redis.stop()
        chroma.stop()
        if pg:
            pg.stop()
    return results


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=8)
    ap.add_argument("--concurrency", type=int, default=16)
    ap.add_argument("--batch", type=int, default=1000)
    ap.add_argument("--kill-batch", type=int, default=200)
    ap.add_argument("--db", choices=["postgresql", "sqlite", "both"], default="both")
    ap.add_argument("--worker-concurrency", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=3, help="interleaved bare/API rounds (the machine is shared)")
    ap.add_argument("--only", choices=["all", "http", "batch", "recovery"], default="all")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    kinds = ["postgresql", "sqlite"] if args.db == "both" else [args.db]
    results = {kind: run_db(kind, args) for kind in kinds}
    if args.json:
        args.json.write_text(json.dumps(results, indent=2, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
