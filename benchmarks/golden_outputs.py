"""Record the project's printed results, and compare two records digit for digit.

A refactoring must leave behaviour alone. This script runs the commands whose outputs
the docs quote and keeps their JSON, so that a record taken before a change can be
compared with one taken after it:

* ``powertrain-demo --cycle C --json`` for UDDS, HWFET, US06 and WLTC 3b (belt CVT,
  fidelity 0, 10 ms): every figure but the wall time and the real-time factor;
* ``cvt-fmu oscillator --case 1|2 --json``;
* ``cvt-fmu belt-pass --model 1|2|3 --json``;
* ``cvt-fmu chain --case 1 --duration 0.05 --json``;
* ``cvt-fmu characterize belt|chain --preset P`` for the shipped maps of the compact
  car's belt and chain and of the belt rig (``TABLE_5_4_BELT``), each compared byte for
  byte with the shipped file; ``--chain-map`` adds the chain rig's (``TABLE_5_1_CHAIN``,
  about 13 minutes on one core).

Usage::

    .venv/bin/python benchmarks/golden_outputs.py record DIR [--only demo|physics] [--chain-map]
    .venv/bin/python benchmarks/golden_outputs.py compare DIR_BEFORE DIR_AFTER

``compare`` prints each differing figure and exits 1 if any differs; the figures are
compared as the JSON has them (every printed digit), the run times left out.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent

#: keys that measure the machine, not the model
TIMING_KEYS = {"wall_s", "realtime_factor", "elapsed_s", "wall_time_s", "time_budget_s"}

CYCLES = ("udds", "hwfet", "us06", "wltc3b")
PHYSICS = {
    "oscillator_case1": ["oscillator", "--case", "1", "--json"],
    "oscillator_case2": ["oscillator", "--case", "2", "--json"],
    "belt_pass_model1": ["belt-pass", "--model", "1", "--json"],
    "belt_pass_model2": ["belt-pass", "--model", "2", "--json"],
    "belt_pass_model3": ["belt-pass", "--model", "3", "--json"],
    "chain_case1": ["chain", "--case", "1", "--duration", "0.05", "--json", "--no-progress"],
}
#: preset -> (variator, shipped map); the compact-car units' maps and the belt rig's are
#: fast, the chain rig's takes the multibody chain's searches
SHIPPED_MAPS = {"COMPACT_CAR_PUSH_BELT": ("belt", "belt"),
                "COMPACT_CAR_CHAIN": ("chain", "chain"),
                "TABLE_5_4_BELT": ("belt", "table_5_4_belt"),
                "TABLE_5_1_CHAIN": ("chain", "table_5_1_chain")}


def _run(args: list[str]) -> str:
    t0 = time.perf_counter()
    proc = subprocess.run(args, capture_output=True, text=True, cwd=REPO, check=False,
                          env={**os.environ, "CI": "1"})
    took = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(args)} exited {proc.returncode}: {proc.stderr[-2000:]}")
    print(f"  {' '.join(Path(a).name if i == 0 else a for i, a in enumerate(args))}: "
          f"{took:.1f} s", flush=True)
    return proc.stdout


def _shipped_map(name: str) -> Path:
    return REPO / "cvt_fmu" / "data" / "maps" / f"{name}.npz"


def record(out: Path, only: str | None, chain_map: bool) -> None:
    out.mkdir(parents=True, exist_ok=True)
    print(f"recording into {out} (load average {os.getloadavg()[0]:.2f})")
    if only in (None, "demo"):
        fmu_dir = out / "fmu"
        _run([str(BIN / "cvt-fmu"), "build", "--out", str(fmu_dir)])
        for cycle in CYCLES:
            _run([str(BIN / "powertrain-demo"), "--fmu-dir", str(fmu_dir), "--no-build",
                  "--cycle", cycle, "--json", str(out / f"demo_{cycle}.json"),
                  "--no-progress"])
    if only in (None, "physics"):
        for name, args in PHYSICS.items():
            (out / f"{name}.json").write_text(_run([str(BIN / "cvt-fmu"), *args]))
        presets = [p for p in SHIPPED_MAPS if chain_map or p != "TABLE_5_1_CHAIN"]
        for preset in presets:
            kind, name = SHIPPED_MAPS[preset]
            target = out / f"map_{name}.npz"
            _run([str(BIN / "cvt-fmu"), "characterize", kind, "--preset", preset,
                  "--out", str(target)])
            same = target.read_bytes() == _shipped_map(name).read_bytes()
            (out / f"map_{name}.identical").write_text(f"{same}\n")
            print(f"  map {name}: {'identical to' if same else 'DIFFERS from'} the shipped file")


def _load(path: Path):
    text = path.read_text()
    try:
        return json.loads(text)
    except json.JSONDecodeError:  # a command that printed text around its JSON
        return json.loads(text[text.index("{"):text.rindex("}") + 1])


def _differences(a, b, where: str = "") -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        found = []
        for key in sorted(set(a) | set(b)):
            if key in TIMING_KEYS:
                continue
            if key not in a or key not in b:
                found.append(f"{where}.{key}: only in {'after' if key in b else 'before'}")
                continue
            found += _differences(a[key], b[key], f"{where}.{key}")
        return found
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{where}: {len(a)} items before, {len(b)} after"]
        return [d for i, (x, y) in enumerate(zip(a, b, strict=True))
                for d in _differences(x, y, f"{where}[{i}]")]
    return [] if a == b or (a != a and b != b) else [f"{where}: {a!r} -> {b!r}"]


def compare(before: Path, after: Path) -> int:
    names = sorted(p.name for p in before.glob("*.json") if not p.name.startswith("map_"))
    bad = 0
    for name in names:
        if not (after / name).is_file():
            print(f"{name}: missing after")
            bad += 1
            continue
        diffs = _differences(_load(before / name), _load(after / name))
        print(f"{name}: {'identical' if not diffs else f'{len(diffs)} figures differ'}")
        for line in diffs[:20]:
            print(f"    {line}")
        bad += bool(diffs)
    for flag in sorted(after.glob("map_*.identical")):
        same = flag.read_text().strip() == "True"
        print(f"{flag.stem}: {'bit-identical to the shipped map' if same else 'DIFFERS'}")
        bad += not same
    print("all identical" if bad == 0 else f"{bad} outputs differ")
    return 1 if bad else 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    rec = sub.add_parser("record", help="run the commands, keep their JSON in DIR")
    rec.add_argument("dir", type=Path)
    rec.add_argument("--only", choices=("demo", "physics"))
    rec.add_argument("--chain-map", action="store_true",
                     help="also regenerate the chain rig's map (about 13 minutes)")
    cmp_ = sub.add_parser("compare", help="compare two records, figure by figure")
    cmp_.add_argument("before", type=Path)
    cmp_.add_argument("after", type=Path)
    args = parser.parse_args(argv)
    if args.command == "record":
        record(args.dir, args.only, args.chain_map)
        return 0
    return compare(args.before, args.after)


if __name__ == "__main__":
    sys.exit(main())
