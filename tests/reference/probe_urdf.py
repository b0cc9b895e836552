#!/usr/bin/env python3
"""Every URDF file of example-robot-data through our importer, against Pinocchio (not in CI).

For each file: the chain from its root link to the leaf whose path has the most moving joints,
on a fixed base; every other moving joint locked at 0 (`locked`), except the mimic joints of the
chain's joints, which follow them. Our side is xtask/lab's `urdf_probe` (the model validated,
derived and checked as `cargo xtask gen` does, H, C, G evaluated at a state); Pinocchio's side is
make_golden.build on the same model file: Pinocchio's own parse of the URDF, its reduced model for
the locked joints and the projection of the mimic joints. Prints one row per file (coordinates,
worst normwise relative deviation of H, C, G, or why the file was rejected) and a summary.

With --tree, each file is imported whole, as one tree from its root link: every moving joint
below the root a coordinate (legs, arms, head, hands and grippers included), the mimic joints
following their leaders (`urdf = { file, base }` with no `tip` or `tips`).

Run from the workspace root:
    .venv/bin/pip install -r tests/reference/requirements.txt example-robot-data
    cargo build --release -p lab --bin urdf_probe
    .venv/bin/python tests/reference/probe_urdf.py [--tree]
"""

import collections
import json
import pathlib
import re
import subprocess
import sys
import tempfile
import tomllib
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import make_golden  # noqa: E402

ROOT = make_golden.ROOT
PROBE = ROOT / "target" / "release" / "urdf_probe"
MOVING = ("revolute", "continuous", "prismatic")


def robots_dir():
    import cmeel  # example-robot-data installs into cmeel's prefix
    return pathlib.Path(cmeel.__path__[0]).parent / "cmeel.prefix" / "share" / "example-robot-data" / "robots"


def longest_chain(root):
    """The root link, the leaf with the most moving joints on its path, and the joints to lock."""
    joints = root.findall("joint")
    children = collections.defaultdict(list)
    parent_of = {}
    for j in joints:
        children[j.find("parent").get("link")].append(j)
        parent_of[j.find("child").get("link")] = j
    links = [l.get("name") for l in root.findall("link")]
    roots = [l for l in links if l not in parent_of]
    if not roots:
        raise ValueError("no root link")
    base = roots[0]
    best, best_count, stack = base, -1, [(base, 0)]
    while stack:
        link, count = stack.pop()
        if count > best_count:
            best, best_count = link, count
        for j in children[link]:
            stack.append((j.find("child").get("link"), count + (j.get("type") in MOVING)))
    path, link = set(), best
    while link != base:
        path.add(parent_of[link].get("name"))
        link = parent_of[link].find("parent").get("link")
    locked = []
    for j in joints:
        name, mimic = j.get("name"), j.find("mimic")
        if j.get("type") not in MOVING or name in path:
            continue
        if mimic is not None and mimic.get("joint") in path:
            continue
        locked.append(name)
    return base, best, best_count, locked


def model_text(file, base, tip, locked):
    lock = ", ".join(f"{json.dumps(n)} = 0.0" for n in locked)
    tip = "" if tip is None else f"tip = {json.dumps(tip)}\n"
    return (
        'name = "probe"\ngravity = [0.0, 0.0, -9.81]\n\n[[arm]]\nname = "r"\nmount = [0.0, 0.0, 0.0]\n\n'
        f"[arm.urdf]\nfile = {json.dumps(str(file))}\nbase = {json.dumps(base)}\n{tip}"
        f'base_mass = "ignore"\nlocked = {{ {lock} }}\n'
    )


def whole_tree(root):
    """The root link, no tip (the whole tree), the count of moving joints, nothing locked."""
    base, _, _, _ = longest_chain(root)
    count = sum(j.get("type") in MOVING for j in root.findall("joint"))
    return base, None, count, []


def deviation(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), 1.0))


def reason(error):
    """The error's message without the file, line and column, numbers and names generalized."""
    text = error.split(": ", 2)[-1] if error.count(": ") >= 2 else error
    text = re.sub(r"`[^`]*`", "`..`", text)
    return re.sub(r"\d+(\.\d+)?", "N", text)[:110]


def main():
    tree = "--tree" in sys.argv[1:]
    robots = robots_dir()
    files = sorted(robots.rglob("*.urdf"))
    rng = np.random.default_rng(2011)
    rows, reasons = [], collections.Counter()
    with tempfile.TemporaryDirectory() as scratch:
        model_path = pathlib.Path(scratch) / "probe.toml"
        for file in files:
            rel = file.relative_to(robots)
            try:
                pick = whole_tree if tree else longest_chain
                base, tip, count, locked = pick(ET.parse(file).getroot())
            except (ET.ParseError, ValueError) as e:
                rows.append((rel, "-", f"not probed: {e}"))
                reasons[f"not probed: {reason(str(e))}"] += 1
                continue
            text = model_text(file, base, tip, locked)
            model_path.write_text(text)
            spec = tomllib.loads(text)
            q = rng.uniform(-1.0, 1.0, 128)
            qd = rng.normal(0.0, 1.0, 128)
            state = [",".join(repr(float(x)) for x in v) for v in (q, qd)]
            out = subprocess.run([PROBE, model_path, *state],
                                 capture_output=True, text=True, check=True)
            ours = json.loads(out.stdout)
            if "error" in ours:
                first = ours["error"].splitlines()[0]
                rows.append((rel, count, "rejected: " + first.split(": ", 1)[-1][:150]))
                reasons["rejected: " + reason(first)] += 1
                continue
            n = len(ours["coordinates"])
            try:
                model, _, _, _, coupling = make_golden.build(spec)
                data = model.createData()
                H, C, G, *_ = make_golden.evaluate(model, data, coupling, 0, [], q[:n], qd[:n], [], [])
                worst = max(deviation(ours["H"], H), deviation(ours["C"], C), deviation(ours["G"], G))
            except Exception as e:  # Pinocchio's side could not build the same system
                rows.append((rel, n, f"imported; Pinocchio side not comparable: {type(e).__name__}: {e}"[:150]))
                reasons["imported, not compared"] += 1
                continue
            verdict = "matches" if worst < 1e-12 else "DIFFERS"
            rows.append((rel, n, f"{verdict} ({worst:.1e}), {len(ours['warnings'])} warnings"))
            reasons[f"imported, {verdict.lower()} Pinocchio to 1e-12"] += 1
    print("| file | N | result |\n|---|---|---|")
    for rel, n, result in rows:
        print(f"| {rel} | {n} | {result} |")
    print(f"\n{len(files)} files:")
    for why, count in reasons.most_common():
        print(f"- {count}: {why}")


if __name__ == "__main__":
    main()
