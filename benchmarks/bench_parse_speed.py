"""How fast `protoact parse` is: whole process, and protocols per second in one process.

1. Whole process: the installed `protoact parse P` run N times in a subprocess (after one untimed
   warm-up run that fills the example index cache and the bytecode cache); prints the median, min
   and max wall time, the median CPU time (user + system) and the peak RSS of the child (wait4).
   Two setups: the default (retrieval from the bundled examples) and `--no-rag`. Bytecode is cached
   in a temporary PYTHONPYCACHEPREFIX, as an installed package runs; where this environment sets
   PYTHONDONTWRITEBYTECODE (every run compiles the project's modules again) the default is also
   timed that way.
2. In process: `run_pipeline` with the rules backend and `build_record` over every protocol of a
   folder set (the BioP2E dev and kb protocols under $PROTOACT_DATA_ROOT/biop2e and the wlp/dev .txt
   files). The process is first warmed up on other protocols (the first 40 wlp/train files: regex
   compilation, the action space, pint, the exemplars' per-reference cache). Then:
   - the first reading of each text (no retrieval): what a batch of new protocols gets; the caches
     keyed by text (quantities read from a sentence, value origins) start cold for these texts;
   - passes over texts already read (median of --passes), without and with retrieval from the
     bundled examples: those caches hit, so these figures are higher than new protocols would give.
   Each figure is given as wall time and as CPU time of this process (user + system), which a busy
   shared machine disturbs less. A protocol the rules refuse ("no recognisable steps") counts as
   parsed: the refusal is its result.
3. Whole process, batch: `protoact parse --batch DIR --out OUT --format record --no-rag` once per
   folder (biop2e/dev, biop2e/kb, wlp/dev) after one untimed run each; protocols/s including start-up.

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


def warm_up_files(data_root: Path, n: int = 40) -> list[Path]:
    """Protocols outside the measured set (the first wlp/train files) to warm a process up with."""
    return sorted((data_root / "wlp" / "train").glob("*.txt"))[:n]


def in_process(data_root: Path, passes: int) -> None:
    from protoact.errors import InputError
    from protoact.pipeline import run_pipeline
    from protoact.pipeline.backends import get_backend
    from protoact.pipeline.record import build_record
    from protoact.pipeline.retrieval import open_retriever

    files = protocol_files(data_root)
    if not files:
        print(f"== in process: no protocols under {data_root} (biop2e/*/*/original_protocol.txt, wlp/dev/*.txt)")
        return
    texts = [f.read_text(encoding="utf-8") for f in files]
    warm = [f.read_text(encoding="utf-8") for f in warm_up_files(data_root)]
    n_biop2e = sum(1 for f in files if "biop2e" in f.parts)
    print(f"== in process: {len(texts)} protocols ({n_biop2e} BioP2E dev+kb, {len(texts) - n_biop2e} wlp/dev), "
          f"run_pipeline + build_record; wall and CPU (user+system of this process) per pass")
    engine = get_backend("rules")
    retriever = open_retriever(None)

    def one_pass(batch: list[str], use_rag: bool) -> tuple[float, float, int]:
        refused = 0
        wall, cpu = time.perf_counter(), time.process_time()
        for text in batch:
            try:
                build_record(run_pipeline(text, None, backend=engine, retriever=retriever if use_rag else None,
                                          use_rag=use_rag))
            except InputError:
                refused += 1
        return time.perf_counter() - wall, time.process_time() - cpu, refused

    def rate(seconds: float) -> str:
        return f"{len(texts) / seconds:6.1f}/s" if seconds > 0 else "   inf/s"

    # Warm-up on other protocols: regex compilation, the action space, pint, the exemplars' cache.
    # The first pass over the measured set then reads each text for the first time (the caches keyed
    # by text are cold, as in a batch of new protocols); later passes read texts already seen, so
    # those caches hit and the figure is higher than a batch of new protocols would give.
    for use_rag in (False, True):
        one_pass(warm, use_rag)
    for name, use_rag in (("rules, no retrieval", False), ("rules, retrieval from examples/", True)):
        before = load()
        if not use_rag:
            wall, cpu, refused = one_pass(texts, use_rag)
            print(f"  {name:<34} first reading of each text: {rate(wall)} wall ({wall * 1000 / len(texts):.1f} ms "
                  f"each), {rate(cpu)} CPU; {refused} refused as having no steps  [{before} -> {load()}]")
            before = load()
        else:
            one_pass(texts, use_rag)  # retrieval results for these texts, untimed
        timed = [one_pass(texts, use_rag) for _ in range(passes)]
        wall = statistics.median(t[0] for t in timed)
        cpu = statistics.median(t[1] for t in timed)
        print(f"  {name:<34} texts seen before (median of {passes}): {rate(wall)} wall, {rate(cpu)} CPU; "
              f"best {rate(min(t[0] for t in timed))} wall  [{before} -> {load()}]")


def cli_batch(data_root: Path) -> None:
    """`protoact parse --batch DIR --out OUT --format record --no-rag` over the same folders, whole process."""
    folders = [data_root / "biop2e" / "dev", data_root / "biop2e" / "kb", data_root / "wlp" / "dev"]
    folders = [f for f in folders if f.is_dir()]
    if not folders:
        return
    print("== whole process: protoact parse --batch DIR --out OUT --format record --no-rag --no-progress "
          "(one process per folder, start-up included)")
    with tempfile.TemporaryDirectory(prefix="bench_parse_batch_") as out:
        env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        env["PYTHONPYCACHEPREFIX"] = str(Path(out) / "pyc")
        before = load()
        wall = cpu = 0.0
        parsed = 0
        for k, folder in enumerate(folders):
            cmd = [*protoact_command(), "parse", "--batch", str(folder), "--out", str(Path(out) / str(k)),
                   "--format", "record", "--no-rag", "--no-progress"]
            run_once(cmd, env)  # warm-up: bytecode
            w, c, _rss, status = run_once(cmd, env)
            wall, cpu = wall + w, cpu + c
            parsed += len(list((Path(out) / str(k)).glob("*.json"))) - 1  # less summary.json
        print(f"  {parsed} protocols in {len(folders)} processes: {parsed / wall:.1f}/s wall ({wall:.1f} s), "
              f"{parsed / cpu:.1f}/s CPU  [{before} -> {load()}]")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--protocol", type=Path, default=DEFAULT_PROTOCOL)
    ap.add_argument("--runs", type=int, default=5, help="whole-process runs per setup")
    ap.add_argument("--passes", type=int, default=2, help="timed in-process passes over the folder set")
    ap.add_argument("--data-root", type=Path, default=Path(os.environ.get("PROTOACT_DATA_ROOT", REPO.parent / "shared")))
    ap.add_argument("--skip-process", action="store_true")
    ap.add_argument("--skip-batch", action="store_true", help="skip the in-process figures")
    ap.add_argument("--skip-cli-batch", action="store_true", help="skip the whole-process --batch figure")
    args = ap.parse_args()
    print(f"python {sys.version.split()[0]}; {load()}")
    if not args.skip_process:
        whole_process(args.protocol.resolve(), args.runs)
    if not args.skip_batch:
        in_process(args.data_root, args.passes)
    if not args.skip_cli_batch:
        cli_batch(args.data_root)


if __name__ == "__main__":
    main()
