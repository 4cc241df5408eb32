"""The long fuzz run: mutated XTF, npz, pipeline and checkpoint inputs, each in its own process.

    python -m benchmarks.fuzz [--xtf 100000] [--others 10000] [--seed 0] [--workers 2]
        [--runs 2000] [--other-targets npz,pipeline,checkpoint] [--timeout 60]
        [--out docs/results/fuzz.md] [--found found.json] [--log results.jsonl]

Every input is the shipped example (the Iver2 XTF line, that line as an npz, examples/fcn.yaml,
the first shipped weights) with one to four mutations (``--runs`` of the XTF files also go through a
whole ``sssbathy run``, flat-seabed estimator and one GeoTIFF) (tests/fuzz/mutations.py) and goes through
the code a user's file meets first (tests/fuzz/targets.py). Each runs in a process forked for it,
so that a crash, a hang (killed after ``--timeout`` s) or a memory blow-up (an address-space limit
of 6 GB) is counted against that input alone. XTF mutations fall mostly on the packet and channel
headers, where a changed value still parses. Prints, per target: inputs, accepted, refused with
one line, bugs (tracebacks, pings lost without a count), hangs, and the largest peak memory of a
child; the inputs that found bugs are written to ``--found`` as recipes for tests/fuzz/corpus.json.
With ``--log``, each input's result is appended to that file as it comes, and a run started again
with the same file and settings does only the inputs it does not hold (a long run survives a stop).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import random
import re
import resource
import select
import shutil
import signal
import sys
import tempfile
import time
import traceback
from pathlib import Path
from typing import TextIO

from tests.fuzz import mutations as m
from tests.fuzz import targets as t

MEMORY_LIMIT_BYTES = 6 * 1024**3


class Inputs:
    """Makes input ``i`` of each target, deterministically from the seed."""

    def __init__(self, seed: int, work: Path) -> None:
        self.seed = seed
        self.xtf = t.EXAMPLE_XTF.read_bytes()
        self.packets = t.packet_starts(self.xtf)
        self.npz = t.npz_arrays(t.example_npz(work / "example.npz"))
        self.pipeline_text = t.EXAMPLE_PIPELINE.read_text()
        self.pipeline_path = t.pipeline_folder(work / "pipeline")
        self.meta, self.state = t.checkpoint_parts(t.example_checkpoint())

    def recipe(self, target: str, i: int) -> list:
        rng = random.Random(f"{self.seed}-{target}-{i}")
        if target in ("xtf", "run"):
            out = []
            for _ in range(rng.randint(1, 4)):
                where = rng.random()
                if where < 0.7:  # a packet's headers: 256-byte ping header and two 64-byte channel headers
                    position = rng.choice(self.packets) + rng.randrange(256 + 2 * 64)
                elif where < 0.8:
                    position = rng.randrange(1024)
                else:
                    position = rng.randrange(len(self.xtf))
                out.append(m.random_mutations(rng, 1, (position / len(self.xtf), (position + 0.5) / len(self.xtf)))[0])
            return out
        if target == "npz":
            return m.random_array_mutations(rng)
        if target == "pipeline":
            return m.random_text_mutations(rng)
        return m.random_meta_mutations(rng)

    def write(self, target: str, recipe: list, folder: Path) -> tuple[Path, object]:
        """The input file and the function that checks it."""
        if target in ("xtf", "run"):
            path = folder / "input.xtf"
            path.write_bytes(m.apply_all(self.xtf, recipe))
            return path, t.read_xtf if target == "xtf" else t.run_xtf
        if target == "npz":
            arrays = self.npz
            for mutation in recipe:
                arrays = mutation.apply(arrays)
            path = folder / "input.npz"
            t.write_npz(arrays, path)
            return path, t.read_npz
        if target == "pipeline":
            text = self.pipeline_text
            for mutation in recipe:
                text = mutation.apply(text)
            self.pipeline_path.write_bytes(m.encode_text(text))
            return self.pipeline_path, t.load_pipeline_file
        meta, state = self.meta, self.state
        for mutation in recipe:
            meta, state = mutation.apply(meta, state)
        path = folder / "input.pt"
        t.write_checkpoint(meta, state, path)
        return path, t.load_weights


def child(inputs: Inputs, target: str, i: int, folder: Path, pipe: int) -> None:
    """Run one input and write its result to ``pipe`` (in the forked process)."""
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT_BYTES, MEMORY_LIMIT_BYTES))
    result: dict = {"target": target, "i": i}
    try:
        recipe = inputs.recipe(target, i)
        result["recipe"] = [dataclasses.asdict(x) | {"type": type(x).__name__} for x in recipe]
        path, check = inputs.write(target, recipe, folder)
        outcome = check(path)
        result.update(status=outcome.status, message=outcome.message)
    except BaseException as error:  # noqa: BLE001 - every escape is what is being counted
        result.update(status="bug", message=f"{type(error).__name__}: {str(error)[:300]}",
                      where=traceback.format_exc().strip().splitlines()[-3:])
    result["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    os.write(pipe, json.dumps(result).encode())
    os._exit(0)


def logged_results(log: Path | None, settings: dict) -> list[dict]:
    """The results an earlier run with the same settings appended to ``log`` (none without one)."""
    if log is None or not log.exists():
        return []
    lines = log.read_text().splitlines()
    if not lines or json.loads(lines[0]) != settings:
        raise SystemExit(f"{log}: written by a run with other settings; remove it or name another --log")
    results = []
    for line in lines[1:]:
        try:
            results.append(json.loads(line))
        except ValueError:  # the last line of a run that was killed while writing it
            break
    return results


def run(inputs: Inputs, jobs: list[tuple[str, int]], workers: int, timeout: float, root: Path,
        done: list[dict], log: TextIO | None) -> list[dict]:
    results, running = list(done), {}
    finished = {(r["target"], r["i"]) for r in done}
    pending = [job for job in reversed(jobs) if job not in finished]
    while pending or running:
        while pending and len(running) < workers:
            target, i = pending.pop()
            folder = root / f"w{len(running)}-{i}"
            folder.mkdir(exist_ok=True)
            read, write = os.pipe()
            pid = os.fork()
            if pid == 0:
                os.close(read)
                child(inputs, target, i, folder, write)
            os.close(write)
            running[read] = (pid, target, i, time.monotonic(), folder, bytearray())
        ready, _, _ = select.select(list(running), [], [], 1.0)
        now = time.monotonic()
        for fd in list(running):
            pid, target, i, started, folder, buffer = running[fd]
            if fd in ready:
                chunk = os.read(fd, 1 << 16)
                if chunk:
                    buffer.extend(chunk)
                    continue
            elif now - started <= timeout:
                continue
            else:
                os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            os.close(fd)
            del running[fd]
            try:
                result = json.loads(buffer.decode())
            except ValueError:
                result = {"target": target, "i": i, "status": "hang" if now - started > timeout else "bug",
                          "message": "killed after the time limit" if now - started > timeout else "the process died"}
            result["seconds"] = round(now - started, 3)
            results.append(result)
            if log is not None:
                log.write(json.dumps(result) + "\n")
                log.flush()
            if len(results) % 5000 == 0:
                bugs = sum(r["status"] in ("bug", "hang") for r in results)
                print(f"{len(results)} of {len(jobs)} inputs, {bugs} bugs or hangs so far", file=sys.stderr, flush=True)
            shutil.rmtree(folder, ignore_errors=True)  # the input and whatever a run wrote beside it
    return results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--xtf", type=int, default=100_000)
    parser.add_argument("--runs", type=int, default=2_000, help="mutated XTF files through a whole run")
    parser.add_argument("--others", type=int, default=10_000, help="inputs of each of npz, pipeline and checkpoint")
    parser.add_argument("--other-targets", default="npz,pipeline,checkpoint",
                        help="which of npz, pipeline, checkpoint get --others inputs (comma-separated)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--timeout", type=float, default=60.0)
    parser.add_argument("--out", type=Path, default=None, help="also write the report here (markdown)")
    parser.add_argument("--found", type=Path, default=None, help="write the inputs that found bugs here (JSON recipes)")
    parser.add_argument("--log", type=Path, default=None, help="append each result here; a rerun resumes from it")
    args = parser.parse_args()
    others = [target for target in ("npz", "pipeline", "checkpoint") if target in args.other_targets.split(",")]
    settings = {"xtf": args.xtf, "runs": args.runs, "others": args.others, "seed": args.seed, "timeout": args.timeout}
    if others != ["npz", "pipeline", "checkpoint"]:
        settings["other_targets"] = others
    done = logged_results(args.log, settings)
    import logging

    logging.disable(logging.CRITICAL)  # the children's warnings about dropped pings are what is being tested, not shown
    import sssbathy.nn.checkpoint  # noqa: F401 - imported once, before the forks
    import sssbathy.pipeline  # noqa: F401
    import sssbathy.readers  # noqa: F401
    import sssbathy.pipeline.runner  # noqa: F401 - imported once, before the forks

    started = time.perf_counter()
    with tempfile.TemporaryDirectory(dir="/dev/shm" if Path("/dev/shm").is_dir() else None) as tmp:
        inputs = Inputs(args.seed, Path(tmp))
        jobs = [("xtf", i) for i in range(args.xtf)] + [("run", i) for i in range(args.runs)]
        jobs += [(target, i) for target in others for i in range(args.others)]
        if args.log is not None and not done:
            args.log.write_text(json.dumps(settings) + "\n")
        log = args.log.open("a") if args.log is not None else None
        try:
            results = run(inputs, jobs, args.workers, args.timeout, Path(tmp), done, log)
        finally:
            if log is not None:
                log.close()
    minutes = (time.perf_counter() - started) / 60
    lines = ["| target | inputs | accepted | refused (one line) | bugs | hangs | slowest (s) | peak memory (MB) |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for target in ("xtf", "run", "npz", "pipeline", "checkpoint"):
        mine = [r for r in results if r["target"] == target]
        if not mine:
            continue
        count = {s: sum(r["status"] == s for r in mine) for s in ("ok", "refused", "bug", "hang")}
        lines.append(f"| {target} | {len(mine)} | {count['ok']} | {count['refused']} | {count['bug']} | {count['hang']} | "
                     f"{max(r['seconds'] for r in mine):.1f} | {max(r.get('peak_mb', 0) for r in mine):.0f} |")
    bugs = [r for r in results if r["status"] in ("bug", "hang")]
    signatures: dict[str, int] = {}
    for r in bugs:
        key = f"{r['target']}: {re.sub(r'/[^ :]*/input[.][a-z]+', 'INPUT', r['message'])[:120]}"
        signatures[key] = signatures.get(key, 0) + 1
    chosen = "" if "other_targets" not in settings else f" --other-targets {','.join(others)}"
    report = [f"`python -m benchmarks.fuzz --xtf {args.xtf} --runs {args.runs} --others {args.others}{chosen} --seed {args.seed}`: "
              f"{len(results)} inputs in {minutes:.1f} min ({args.workers} workers)"
              + (f", {len(done)} of them from an earlier start (--log)" if done else ""), "", *lines, ""]
    report += [f"- {n} x {key}" for key, n in sorted(signatures.items(), key=lambda kv: -kv[1])] or ["No bugs or hangs."]
    print("\n".join(report))
    if args.out:
        args.out.write_text("# The long fuzz run\n\n" + "\n".join(report) + "\n")
    if args.found:
        args.found.write_text(json.dumps(bugs, indent=1))
    sys.exit(1 if bugs else 0)


if __name__ == "__main__":
    main()
