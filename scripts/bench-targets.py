#!/usr/bin/env python3
"""The performance targets of the README's Performance table, measured in one go, optionally side
by side with another version built from its commit.

    scripts/bench-targets.py [--base COMMIT] [--rounds N] [--no-callgrind] [--criterion]
                             [--numba PYTHON]

Builds this checkout's `ptc` command and profiling examples (release), and with `--base` the same
from COMMIT in a worktree under `target/bench-targets/` (with a target directory of its own, so
the two builds do not disturb each other; the bases share it, and the examples a base lacks are
removed from it before that base is measured). Then, in `--rounds` rounds, each round measuring every version
in turn (interleaved, since the machine's speed drifts):

- one closed-loop right-hand side of `paper-fig2` (`rhs_prof`, mean of 2·10⁶ calls);
- one disturbed PTC run and one disturbed ITC run of `paper-fig2` (`fig2_run`, minimum of 40),
  and the PTC run with its final state only (`fig2_run 40 end`, as numba's loop keeps it);
- `ptc run --runs 1000` on 2 threads and on 1 (wall time, and the Monte Carlo part from
  `summary.json`);
- the Panda's `M + nle` and one PTC torque with obstacle avoidance (`panda_prof`, mean of 10⁶).

A version without one of the examples (or, for the ITC run, without `PTC_ITC` in its `fig2_run`)
skips those rows. Where `valgrind` is installed (and unless `--no-callgrind`), each quantity's
instruction count is taken once per version under callgrind: per call as the difference of two
counts, per run as the whole process. Last, it checks that this version's `ptc run --runs 1000`
writes the same `runs.csv` and `points.json` on 1 and 2 threads. With `--criterion` it also
builds the criterion benches of these rows (`simulation`, `dynamics`, `obstacles`) for every
version and takes their medians in the same interleaved rounds (1 s of warm-up and 3 s of
measurement each, about a minute per version and round). With `--numba PYTHON` (an
interpreter with numba and NumPy), it runs `scripts/bench-numba.py` with it too: the disturbed PTC
run against a numba right-hand side in a hand-written Dormand-Prince loop, interleaved.

Prints a Markdown table: minimum–maximum over the rounds, and instructions. Not run by the tests
(a full measurement takes several minutes); needs only Python's standard library, git and cargo.
"""

from __future__ import annotations

import argparse
import filecmp
import json
import os
import re
import shutil
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
WORK = os.path.join(ROOT, "target", "bench-targets")
EXAMPLES = ("rhs_prof", "fig2_run", "panda_prof")


class Version:
    """A built version: its name, its source tree and its target directory."""

    def __init__(self, name: str, src: str, target: str):
        self.name, self.src, self.target = name, src, target

    def exe(self, name: str) -> str:
        sub = "" if name == "ptc" else "examples"
        return os.path.join(self.target, "release", sub, name)

    def has(self, name: str) -> bool:
        return os.access(self.exe(name), os.X_OK)

    def has_itc_run(self) -> bool:
        src = os.path.join(self.src, "crates", "ptc", "examples", "fig2_run.rs")
        return self.has("fig2_run") and "PTC_ITC" in open(src, encoding="utf-8").read()

    def has_end_run(self) -> bool:
        src = os.path.join(self.src, "crates", "ptc", "examples", "fig2_run.rs")
        return self.has("fig2_run") and "run_end_only" in open(src, encoding="utf-8").read()


def run(cmd: list[str], env: dict | None = None, cwd: str | None = None) -> str:
    full = dict(os.environ, **(env or {}))
    out = subprocess.run(cmd, check=True, capture_output=True, text=True, env=full, cwd=cwd)
    return out.stdout


def build(v: Version) -> None:
    env = {"CARGO_TARGET_DIR": v.target}
    cargo = ["cargo", "build", "--release", "--locked"]
    print(f"building {v.name} ({v.src})", file=sys.stderr)
    run(cargo + ["-p", "ptc-cli"], env, v.src)
    for ex in EXAMPLES:
        if os.path.exists(os.path.join(v.src, "crates", "ptc", "examples", ex + ".rs")):
            run(cargo + ["-p", "ptc", "--example", ex], env, v.src)
        elif os.path.exists(v.exe(ex)):
            # an example this version lacks, left in the shared target directory by another
            # base: measuring it would measure that other version
            os.remove(v.exe(ex))


# The criterion benches of the table's rows: (bench target, benchmark id, key).
BENCHES = [
    ("simulation", "closed_loop_rhs_paper_fig2", "c_rhs"),
    ("simulation", "paper_fig2/ptc_disturbed_run", "c_ptc_run"),
    ("simulation", "paper_fig2/itc_disturbed_run", "c_itc_run"),
    ("simulation", "paper_fig2/scenario_ptc_disturbed_run", "c_ptc_run_end"),
    ("dynamics", "panda9/M+nle", "c_panda_mnle"),
    ("obstacles", "panda7/ptc_torque_with_obstacles", "c_panda_torque"),
]
UNITS = {"ps": 1e-12, "ns": 1e-9, "µs": 1e-6, "us": 1e-6, "ms": 1e-3, "s": 1.0}


def build_benches(v: Version) -> dict[str, str]:
    """The executables of the criterion benches of `BENCHES` that this version has."""
    exes: dict[str, str] = {}
    for bench in sorted({b for b, _, _ in BENCHES}):
        if not os.path.exists(os.path.join(v.src, "crates", "ptc", "benches", bench + ".rs")):
            continue
        out = subprocess.run(
            ["cargo", "bench", "--locked", "-p", "ptc", "--bench", bench, "--no-run"],
            check=True, capture_output=True, text=True, cwd=v.src,
            env=dict(os.environ, CARGO_TARGET_DIR=v.target),
        )
        m = re.search(r"Executable .*\((.+)\)", out.stderr)
        if m:
            exe = m.group(1)
            exes[bench] = exe if os.path.isabs(exe) else os.path.join(v.src, exe)
    return exes


def criterion(exes: dict[str, str], cwd: str) -> dict[str, float]:
    """The criterion median of every bench of `BENCHES` in `exes`, in seconds."""
    r: dict[str, float] = {}
    for bench, name, key in BENCHES:
        if bench not in exes:
            continue
        text = run([exes[bench], "--bench", "^" + re.escape(name) + "$", "--warm-up-time", "1",
                    "--measurement-time", "3", "--noplot"], cwd=cwd)
        m = re.search(r"time:\s+\[\S+ \S+ (\S+) (\S+) \S+ \S+\]", text)
        if m and m.group(2) in UNITS:
            r[key] = float(m.group(1)) * UNITS[m.group(2)]
    return r


def base_version(commit: str) -> Version:
    sha = run(["git", "rev-parse", "--verify", commit + "^{commit}"], cwd=ROOT).strip()
    src = os.path.join(WORK, "base-" + sha[:12])
    if not os.path.isdir(src):
        os.makedirs(WORK, exist_ok=True)
        run(["git", "worktree", "add", "--detach", "--force", src, sha], cwd=ROOT)
    return Version("base " + sha[:12], src, os.path.join(WORK, "base-target"))


def number(pattern: str, text: str) -> float:
    m = re.search(pattern, text)
    if not m:
        raise RuntimeError(f"no match for {pattern!r} in:\n{text}")
    return float(m.group(1))


def study(v: Version, threads: int, out: str) -> tuple[float, float]:
    """`ptc run --runs 1000` on `threads` threads: wall time and Monte Carlo part (s)."""
    shutil.rmtree(out, ignore_errors=True)
    t0 = time.perf_counter()
    run([v.exe("ptc"), "run", "--runs", "1000", "--threads", str(threads), "--out", out, "--quiet"])
    wall = time.perf_counter() - t0
    with open(os.path.join(out, "summary.json"), encoding="utf-8") as f:
        mc = json.load(f)["monte_carlo"].get("wall_seconds", float("nan"))
    return wall, mc


def measure(v: Version, out: str) -> dict[str, float]:
    """One round of every quantity this version can measure (times in the row's unit)."""
    r: dict[str, float] = {}
    if v.has("rhs_prof"):
        r["rhs"] = number(r"([0-9.]+) ns per rhs", run([v.exe("rhs_prof"), "2000000"]))
    run_time = r"(?m)^min seconds per run: ([0-9.e+-]+)"
    if v.has("fig2_run"):
        r["ptc_run"] = 1e3 * number(run_time, run([v.exe("fig2_run"), "40"]))
    if v.has_end_run():
        r["ptc_run_end"] = 1e3 * number(run_time, run([v.exe("fig2_run"), "40", "end"]))
    if v.has_itc_run():
        r["itc_run"] = 1e3 * number(run_time, run([v.exe("fig2_run"), "40"], {"PTC_ITC": "1"}))
    r["study2"], r["mc2"] = study(v, 2, out)
    r["study1"], r["mc1"] = study(v, 1, out)
    if v.has("panda_prof"):
        for mode, key in (("dynamics", "panda_mnle"), ("torque", "panda_torque")):
            text = run([v.exe("panda_prof"), "1000000", mode])
            r[key] = 1e-3 * number(r"([0-9.]+) ns per evaluation", text)
    return r


def instructions(cmd: list[str], env: dict | None = None) -> int:
    """Instructions of one process under callgrind."""
    full = dict(os.environ, **(env or {}))
    p = subprocess.run(
        ["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null"] + cmd,
        check=True, capture_output=True, text=True, env=full,
    )
    return int(re.search(r"refs:\s+([0-9,]+)", p.stderr).group(1).replace(",", ""))


def counts(v: Version) -> dict[str, float]:
    """Instruction counts: per call (the difference of two counts) or per process."""
    c: dict[str, float] = {}

    def per_call(exe: str, big: int, small: int, *args: str) -> float:
        return (instructions([exe, str(big), *args]) - instructions([exe, str(small), *args])) / (
            big - small
        )

    if v.has("rhs_prof"):
        c["rhs"] = per_call(v.exe("rhs_prof"), 110000, 10000)
    if v.has("fig2_run"):
        c["ptc_run"] = instructions([v.exe("fig2_run"), "1"])
    if v.has_end_run():
        c["ptc_run_end"] = instructions([v.exe("fig2_run"), "1", "end"])
    if v.has_itc_run():
        c["itc_run"] = instructions([v.exe("fig2_run"), "1"], {"PTC_ITC": "1"})
    if v.has("panda_prof"):
        c["panda_mnle"] = per_call(v.exe("panda_prof"), 11000, 1000, "dynamics")
        c["panda_torque"] = per_call(v.exe("panda_prof"), 11000, 1000, "torque")
    return c


ROWS = [
    ("rhs", "one closed-loop right-hand side, `paper-fig2`", "ns", "≤ 45 ns"),
    ("ptc_run", "one disturbed PTC run, `paper-fig2`", "ms", "≤ 1.5 ms"),
    ("ptc_run_end", "the same run, the final state only (`fig2_run end`)", "ms", ""),
    ("itc_run", "one disturbed ITC run, `paper-fig2`", "ms", ""),
    ("study2", "`ptc run --runs 1000`, 2 threads", "s", "≤ 2 s"),
    ("mc2", "its Monte Carlo part, 2 threads", "s", ""),
    ("study1", "`ptc run --runs 1000`, 1 thread", "s", ""),
    ("mc1", "its Monte Carlo part, 1 thread", "s", ""),
    ("panda_mnle", "Panda, 9 joints: `M + nle`", "µs", "≤ 0.5 µs"),
    ("panda_torque", "Panda, 7 joints: PTC torque with obstacles", "µs", "≤ 1 µs"),
    ("c_rhs", "criterion `closed_loop_rhs_paper_fig2`", "ns", "≤ 45 ns"),
    ("c_ptc_run", "criterion `paper_fig2/ptc_disturbed_run`", "ms", "≤ 1.5 ms"),
    ("c_ptc_run_end", "criterion `paper_fig2/scenario_ptc_disturbed_run`", "ms", ""),
    ("c_itc_run", "criterion `paper_fig2/itc_disturbed_run`", "ms", ""),
    ("c_panda_mnle", "criterion `panda9/M+nle`", "µs", "≤ 0.5 µs"),
    ("c_panda_torque", "criterion `panda7/ptc_torque_with_obstacles`", "µs", "≤ 1 µs"),
]
SCALE = {"ns": 1e9, "µs": 1e6, "ms": 1e3, "s": 1.0}


def cell(values: list[float], count: float | None, unit: str) -> str:
    if not values:
        return "—"
    lo, hi = min(values), max(values)
    digits = 3 if hi < 10 else 1
    text = f"{lo:.{digits}f}–{hi:.{digits}f}" if len(values) > 1 else f"{lo:.{digits}f}"
    text += unit if unit == "×" else " " + unit
    if count is not None:
        text += f"; {count / 1e6:.2f} M instructions" if count > 1e6 else f"; {count:.0f} instructions"
    return text


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--base", help="a commit to measure side by side")
    ap.add_argument("--rounds", type=int, default=3, help="interleaved rounds (default 3)")
    ap.add_argument("--no-callgrind", action="store_true", help="skip the instruction counts")
    ap.add_argument("--criterion", action="store_true",
                    help="the criterion benches of the rows too, in the same rounds")
    ap.add_argument("--numba", metavar="PYTHON", help="a Python with numba: run bench-numba.py")
    a = ap.parse_args()
    if a.rounds < 1:
        ap.error("--rounds: at least 1")
    versions = [Version("this version", ROOT, os.path.join(ROOT, "target"))]
    if a.base:
        versions.append(base_version(a.base))
    for v in versions:
        build(v)
    benches = [build_benches(v) if a.criterion else {} for v in versions]
    os.makedirs(WORK, exist_ok=True)
    out = os.path.join(WORK, "study")
    times: list[dict[str, list[float]]] = [{} for _ in versions]
    unit_of = {key: unit for key, _, unit, _ in ROWS}
    for k in range(a.rounds):
        for v, t, exes in zip(versions, times, benches):
            print(f"round {k + 1}/{a.rounds}: {v.name}", file=sys.stderr)
            for key, x in measure(v, out).items():
                t.setdefault(key, []).append(x)
            # the criterion medians, in the row's unit
            for key, x in criterion(exes, WORK).items():
                t.setdefault(key, []).append(x * SCALE[unit_of[key]])
    use_cg = not a.no_callgrind and shutil.which("valgrind") is not None
    cg = [counts(v) if use_cg else {} for v in versions]
    # the same files on 1 and 2 threads (this version)
    one, two = os.path.join(WORK, "study-1"), os.path.join(WORK, "study-2")
    study(versions[0], 1, one)
    study(versions[0], 2, two)
    same = all(filecmp.cmp(os.path.join(one, f), os.path.join(two, f), shallow=False)
               for f in ("runs.csv", "points.json"))

    header = ["what", "target"] + [v.name for v in versions]
    print("| " + " | ".join(header) + " |")
    print("|" + " --- |" * len(header))
    for key, label, unit, target in ROWS:
        cells = [cell(t.get(key, []), c.get(key), unit) for t, c in zip(times, cg)]
        print(f"| {label} | {target} | " + " | ".join(cells) + " |")
    for v, t in zip(versions, times):
        if t.get("mc1") and t.get("mc2"):
            ratios = [x / y for x, y in zip(t["mc1"], t["mc2"])]
            print(f"\n{v.name}: Monte Carlo part 1 → 2 threads {cell(ratios, None, '×')} "
                  "(target ≥ 1.9×)")
    print(f"\nthis version: runs.csv and points.json {'identical' if same else 'DIFFER'} "
          "on 1 and 2 threads")
    if a.numba:
        script = os.path.join(ROOT, "scripts", "bench-numba.py")
        text = run([a.numba, script, str(max(a.rounds, 3))])
        print("\nagainst numba (target: 10x):\n" + text.strip())
    if not same:
        sys.exit(1)


if __name__ == "__main__":
    try:
        main()
    except subprocess.CalledProcessError as e:
        detail = (e.stderr or "").strip().splitlines()[-5:]
        sys.exit(f"bench-targets: `{' '.join(map(str, e.cmd))}` failed with status {e.returncode}"
                 + "".join("\n  " + line for line in detail))
    except BrokenPipeError:
        # the reader of the table went away (`| head`): nothing more to say
        sys.stderr.close()
        os._exit(1)
