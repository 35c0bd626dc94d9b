"""The fault campaign: kill a small pipeline at seeded points, rerun it, and check that it ends
byte for byte where an uninterrupted run does, with nothing left behind.

    python tests/fault_campaign.py [--kills 20] [--seed 0] [--work DIR]

A reference run gives each stage's time window (stages.json). The campaign then draws kill
times uniformly inside the windows of data generation, training and evaluation (a seeded draw,
the points spread over the three), starts the pipeline on an empty cache, sends SIGKILL to its
process group at that time, reruns it to the end and compares trials.csv, trajectories.csv,
table3.csv and the model's best.ckpt with the reference's, and looks for .partial, .work or
.lock leftovers. Then it sends SIGINT (Ctrl-C, to the command line) and SIGTERM (a scheduler's
stop, to the whole process group) once in each stage: the run must end with exit status 130 or
143 and one line, with no process of its group left, and its rerun must match too.
Prints one line per point and a summary;
exit status 0 when every point matched.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

CONFIG = ["+experiment=smoke", "dataset.n_trajectories=4", "dataset.workers=2", "train.epochs=3",
          "trials.n_trials=3", "evaluation.workers=2", "progress=false"]
COMPARED = ("trials.csv", "trajectories.csv", "table3.csv")
STAGES = ("dataset", "train", "evaluate")
CLEAN_STOPS = {signal.SIGINT: (130, "mts: interrupted"), signal.SIGTERM: (143, "mts: terminated")}


def start(work: Path, name: str) -> tuple[subprocess.Popen, Path, Path]:
    cache, run = work / name / "cache", work / name / "run"
    proc = subprocess.Popen([sys.executable, "-m", "mts.experiments", *CONFIG, f"paths.cache_dir={cache}",
                             f"hydra.run.dir={run}"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, start_new_session=True, preexec_fn=_as_from_a_terminal)
    return proc, cache, run


def _as_from_a_terminal() -> None:
    """Ctrl-C as a terminal delivers it, however the campaign was started (a shell's background
    job ignores SIGINT, and a child inherits that)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def finish(work: Path, name: str) -> tuple[Path, Path, float]:
    t0 = time.perf_counter()
    proc, cache, run = start(work, name)
    _, err = proc.communicate(timeout=900)
    if proc.returncode != 0:
        raise SystemExit(f"fault campaign: run {name} failed:\n{err[-2000:]}")
    return cache, run, time.perf_counter() - t0


def outputs(cache: Path, run: Path) -> dict[str, bytes]:
    (model,) = [p for p in (cache / "models").iterdir() if not p.name.startswith(".")]
    return {**{name: (run / name).read_bytes() for name in COMPARED},
            "best.ckpt": (model / "checkpoints" / "best.ckpt").read_bytes()}


def leftovers(cache: Path) -> list[str]:
    return sorted(str(p.relative_to(cache)) for p in cache.rglob(".*")
                  if p.suffix in (".partial", ".work", ".lock"))


def windows(run: Path, total: float) -> dict[str, tuple[float, float]]:
    """Each stage's (start, end) in seconds after launch: start-up first, then the stages in order."""
    stages = json.loads((run / "stages.json").read_text())
    spent = sum(stages[s]["seconds"] for s in STAGES)
    t = total - spent - 2.0  # start-up before the first stage, the reports after the last
    out = {}
    for stage in STAGES:
        out[stage] = (t, t + stages[stage]["seconds"])
        t += stages[stage]["seconds"]
    return out


def group_left(pgid: int) -> int:
    """Processes still in the run's process group (its workers and training child included), after
    a grace of two seconds for the kernel to reap them."""
    deadline = time.monotonic() + 2
    while True:
        left = sum(1 for stat in Path("/proc").glob("[0-9]*/stat") if _pgid_of(stat) == pgid)
        if not left or time.monotonic() > deadline:
            return left
        time.sleep(0.1)


def _pgid_of(stat: Path) -> int | None:
    try:
        return int(stat.read_text().rsplit(")", 1)[1].split()[2])
    except (OSError, IndexError, ValueError):
        return None


def kill_points(spans: dict[str, tuple[float, float]], kills: int, seed: int) -> list[tuple[str, float]]:
    rng = np.random.default_rng(seed)
    per_stage = [kills // len(STAGES) + (i < kills % len(STAGES)) for i in range(len(STAGES))]
    # The first 80 % of each window: a rerun's stages vary in length, and a point must land inside.
    return [(stage, float(rng.uniform(a, a + 0.8 * (b - a)))) for stage, n in zip(STAGES, per_stage)
            for a, b in [spans[stage]] for _ in range(n)]


def run_point(work: Path, name: str, stage: str, at: float, sig: int, reference: dict) -> tuple[bool, str]:
    proc, cache, run = start(work, name)
    time.sleep(at)
    if proc.poll() is not None:
        err = proc.stderr.read().strip().splitlines()
        return False, f"finished before the signal (exit {proc.returncode}: {err[-1:] or 'no output'})"
    (os.kill if sig == signal.SIGINT else os.killpg)(proc.pid, sig)
    _, err = proc.communicate(timeout=300)
    notes = []
    if sig in CLEAN_STOPS:
        code, line = CLEAN_STOPS[sig]
        lines = err.strip().splitlines()
        clean = proc.returncode == code and "Traceback" not in err and lines and lines[-1].startswith(line)
        notes.append(f"exit {code}, one line" if clean else f"exit {proc.returncode}: {lines[-1:] or err[-300:]}")
        left = group_left(proc.pid)
        if left:
            notes.append(f"{left} processes of the job left")
        if not clean or left:
            return False, "; ".join(notes)
    cache, run, _ = finish(work, name)
    same = outputs(cache, run) == reference
    left = leftovers(cache)
    notes.append("identical" if same else "DIFFERENT outputs")
    if left:
        notes.append(f"leftovers {left}")
    shutil.rmtree(work / name, ignore_errors=True)
    return same and not left, "; ".join(notes)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--kills", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--work", type=Path, default=None)
    args = parser.parse_args(argv)
    work = args.work or Path(tempfile.mkdtemp(prefix="mts-faults-"))
    t_start = time.perf_counter()
    cache, run, total = finish(work, "reference")
    reference = outputs(cache, run)
    spans = windows(run, total)
    print(f"reference run {total:.1f} s; stage windows " +
          ", ".join(f"{s} {a:.1f}-{b:.1f} s" for s, (a, b) in spans.items()), flush=True)
    points = [(stage, at, signal.SIGKILL) for stage, at in kill_points(spans, args.kills, args.seed)]
    points += [(stage, a + frac * (b - a), sig) for sig, frac in ((signal.SIGINT, 0.3), (signal.SIGTERM, 0.5))
               for stage, (a, b) in spans.items()]
    passed = 0
    for number, (stage, at, sig) in enumerate(points):
        ok, note = run_point(work, f"point{number:02d}", stage, at, sig, reference)
        passed += ok
        print(f"{'ok  ' if ok else 'FAIL'} {signal.Signals(sig).name:7s} {stage:8s} at {at:5.1f} s: {note}", flush=True)
    print(f"{passed} of {len(points)} points ended identical with nothing left behind; "
          f"campaign wall time {time.perf_counter() - t_start:.0f} s")
    return 0 if passed == len(points) else 1


if __name__ == "__main__":
    sys.exit(main())
