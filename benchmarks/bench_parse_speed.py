"""How fast `protoact parse` is: whole process, and protocols per second in one process.

1. Whole process: the installed `protoact parse P` run N times in a subprocess (after one untimed
   warm-up run that fills the example index cache and the bytecode cache); prints the median, min
   and max wall time, the median CPU time (user + system) and the peak RSS of the child (wait4).
   Two setups: the default (retrieval from the bundled examples) and `--no-rag`. Bytecode is cached
   in a temporary PYTHONPYCACHEPREFIX, as an installed package runs; where this environment sets
   PYTHONDONTWRITEBYTECODE (every run compiles the project's modules again) the default is also
   timed that way.
2. In process: `run_pipeline` with the rules backend over every protocol of a folder set (the
   BioP2E dev and kb protocols under $PROTOACT_DATA_ROOT/biop2e and the wlp/dev .txt files), one
   untimed pass first (regex compilation, the exemplars' per-reference cache) and then timed
   passes; prints protocols/s without retrieval and with retrieval from the bundled examples.
   A protocol the rules refuse ("no recognisable steps") counts as parsed: the refusal is its result.

The machine's load average (os.getloadavg) is printed beside every figure: on a shared 2-core
machine a load of 4 roughly halves what one process gets. No figure is asserted; this prints only.
The rules were tuned on BioP2E dev and kb and on examples/; speed does not depend on that.

    PROTOACT_DATA_ROOT=../shared .venv/bin/python benchmarks/bench_parse_speed.py [--runs 5] [--passes 2]
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
DEFAULT_PROTOCOL = REPO / "examples" / "hek293-passage-trypsin" / "original_protocol.txt"


def load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"load {one:.2f} {five:.2f} {fifteen:.2f} on {os.cpu_count()} CPUs"


def protoact_command() -> list[str]:
    beside = Path(sys.executable).parent / "protoact"
    found = str(beside) if beside.exists() else shutil.which("protoact")
    if not found:
        sys.exit("the `protoact` command is not installed beside this Python or on PATH")
    return [found]


def run_once(cmd: list[str], env: dict[str, str]) -> tuple[float, float, int, int]:
    """(wall s, CPU s, peak RSS KiB, exit status) of one child."""
    with tempfile.TemporaryFile() as err:
        started = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err, env=env)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - started
        proc.returncode = os.waitstatus_to_exitcode(status)
        if proc.returncode != 0:
            err.seek(0)
            sys.stderr.write(err.read().decode("utf-8", "replace")[-2000:])
    return wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss, proc.returncode


def whole_process(protocol: Path, runs: int) -> None:
    print(f"== whole process: protoact parse {protocol.relative_to(REPO) if protocol.is_relative_to(REPO) else protocol}")
    base = [*protoact_command(), "parse", str(protocol)]
    with tempfile.TemporaryDirectory(prefix="bench_parse_pyc_") as pyc:
        cached = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        cached["PYTHONPYCACHEPREFIX"] = pyc
        setups = [("default (retrieval from examples/)", base, cached), ("--no-rag", [*base, "--no-rag"], cached)]
        if os.environ.get("PYTHONDONTWRITEBYTECODE"):
            setups.append(("default, PYTHONDONTWRITEBYTECODE=1 (as set here)", base, dict(os.environ)))
        for name, cmd, env in setups:
            run_once(cmd, env)  # warm-up: example index cache, bytecode
            before = load()
            results = [run_once(cmd, env) for _ in range(runs)]
            walls = [r[0] for r in results]
            failed = sum(1 for r in results if r[3] != 0)
            print(f"  {name:<50} wall median {statistics.median(walls):.2f} s (min {min(walls):.2f}, "
                  f"max {max(walls):.2f}, n={runs}); CPU median {statistics.median(r[1] for r in results):.2f} s; "
                  f"peak RSS {max(r[2] for r in results) / 1024:.0f} MiB"
                  + (f"; {failed} FAILED" if failed else "") + f"  [{before} -> {load()}]")


def protocol_files(data_root: Path) -> list[Path]:
    files = sorted((data_root / "biop2e").glob("*/*/original_protocol.txt"))
    files += sorted((data_root / "wlp" / "dev").glob("*.txt"))
    return files


def in_process(data_root: Path, passes: int) -> None:
    from protoact.errors import InputError
    from protoact.pipeline import run_pipeline
    from protoact.pipeline.backends import get_backend
    from protoact.pipeline.retrieval import open_retriever

    files = protocol_files(data_root)
    if not files:
        print(f"== in process: no protocols under {data_root} (biop2e/*/*/original_protocol.txt, wlp/dev/*.txt)")
        return
    texts = [f.read_text(encoding="utf-8") for f in files]
    n_biop2e = sum(1 for f in files if "biop2e" in f.parts)
    print(f"== in process: {len(texts)} protocols ({n_biop2e} BioP2E dev+kb, {len(texts) - n_biop2e} wlp/dev)")
    engine = get_backend("rules")
    retriever = open_retriever(None)

    def one_pass(use_rag: bool) -> tuple[float, int]:
        refused = 0
        started = time.perf_counter()
        for text in texts:
            try:
                run_pipeline(text, None, backend=engine, retriever=retriever if use_rag else None, use_rag=use_rag)
            except InputError:
                refused += 1
        return time.perf_counter() - started, refused

    for name, use_rag in (("rules, no retrieval", False), ("rules, retrieval from examples/", True)):
        first, refused = one_pass(use_rag)
        timed = []
        before = load()
        for _ in range(passes):
            timed.append(one_pass(use_rag)[0])
        best, median = min(timed), statistics.median(timed)
        print(f"  {name:<34} {len(texts) / median:7.1f} protocols/s (median of {passes} passes, "
              f"{median * 1000 / len(texts):.1f} ms each; best {len(texts) / best:.1f}/s; untimed first pass "
              f"{len(texts) / first:.1f}/s); {refused} refused as having no steps  [{before} -> {load()}]")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--protocol", type=Path, default=DEFAULT_PROTOCOL)
    ap.add_argument("--runs", type=int, default=5, help="whole-process runs per setup")
    ap.add_argument("--passes", type=int, default=2, help="timed in-process passes over the folder set")
    ap.add_argument("--data-root", type=Path, default=Path(os.environ.get("PROTOACT_DATA_ROOT", REPO.parent / "shared")))
    ap.add_argument("--skip-process", action="store_true")
    ap.add_argument("--skip-batch", action="store_true")
    args = ap.parse_args()
    print(f"python {sys.version.split()[0]}; {load()}")
    if not args.skip_process:
        whole_process(args.protocol.resolve(), args.runs)
    if not args.skip_batch:
        in_process(args.data_root, args.passes)


if __name__ == "__main__":
    main()
