"""Fuzz test of `oscillon check` and `oscillon run` (issue: nothing wrong ever finishes with exit 0).

Every key of the resolved configuration (the documented key table, as `oscillon check` prints
it) is mutated: wrong types, boundaries, NaN, inf, huge and tiny magnitudes, unicode,
duplicate keys and unknown sections. Each mutated run file goes through `oscillon check`, which
must exit 0 or 2 (never 1, never a signal). A deterministic sample of the accepted ones is then
run tiny: no signal, exit status 0, 1, 2 (or our time limit), and an exit-0 run has finite
energies in results.h5.

usage: fuzz_run_files.py OSCILLON WORKDIR
"""
import os
import random
import subprocess
import sys
import tomllib

import h5py
import numpy as np

OSC, WORK = sys.argv[1], sys.argv[2]
BASE = """[system]
N = 40
Lx = 6.0
Ly = 6.0
seed = 5
initial_speed = 1.0
[output]
gsd_every = 1
checkpoint_every = 1
[[stage]]
name = "one"
cycles = 2
[[stage]]
name = "two"
cycles = 1
"""

VALUES = ["0", "-1", "1", "2", "-0.0", "0.5", "1e-300", "-1e-300", "1e-10", "1e300", "1e308", "-1e308",
          "nan", "inf", "-inf", "9223372036854775807", "-9223372036854775808", "4611686018427387904",
          "2000000000", "3", "0.999999", "true", '"text"', '"ünïcødé ☃"', '""', "[1, 2]", "{ a = 1 }",
          "1979-05-27", '"none"', '"xy"', '"constant"']


def resolved_keys():
    out = subprocess.run([OSC, "check", "--full", write("base.toml", BASE)], capture_output=True, text=True, check=True).stdout
    doc = tomllib.loads(out)
    keys = [("system", k) for k in doc["system"]] + [("output", k) for k in doc["output"]]
    for section in ("grains", "plate", "sidewalls", "drive"):
        keys += [(section, k) for k in doc["stage"][0][section]]
    keys += [("drive", "A"), ("drive", "f"), ("stage", "cycles"), ("stage", "name"), ("", "cycles")]
    return keys


def write(name, text):
    path = os.path.join(WORK, name)
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(text)
    return path


def mutate(section, key, value, text=BASE):
    """text with section.key = value (a stage key goes into the first [[stage]])."""
    if section == "stage":
        if key == "cycles":
            return text.replace('name = "one"\ncycles = 2\n', f'name = "one"\ncycles = {value}\n', 1)
        return text.replace('name = "one"\n', f"name = {value}\n", 1)
    if section == "":
        return f"{key} = {value}\n" + text
    if f"[{section}]\n" in text:
        return text.replace(f"[{section}]\n", f"[{section}]\n{key} = {value}\n", 1)
    return text.replace("[[stage]]", f"[{section}]\n{key} = {value}\n[[stage]]", 1)


def cases():
    rng = random.Random(19)
    always = ["nan", "inf", "1e308", "1e-300", "-1", "0"]
    for section, key in resolved_keys():  # the extremes, and 3 more values drawn for each key
        for value in always + rng.sample([v for v in VALUES if v not in always], 3):
            yield f"{section}.{key}={value}", mutate(section, key, value)
    for section, key in resolved_keys()[:12]:  # a duplicate key (invalid TOML) and an unknown one
        yield f"dup {section}.{key}", mutate(section, key, "1").replace(f"{key} = 1\n", f"{key} = 1\n{key} = 2\n")
        yield f"unknown {section}.{key}x", mutate(section, key + "x", "1")
    for name in ("systems", "output2", "stage.grains", "ünï"):
        yield f"unknown section {name}", BASE + f'["{name}"]\na = 1\n'
    yield "duplicate stage names", BASE.replace('name = "two"', 'name = "one"')
    yield "two drive forms", BASE + "[drive]\nGamma = 3\nA = 1\n"
    for _ in range(30):  # a few keys at once
        picks = rng.sample(resolved_keys(), 3)
        text = BASE
        for section, key in picks:
            text = mutate(section, key, rng.choice(VALUES), text)
        yield "mixed " + ",".join(f"{s}.{k}" for s, k in picks), text


def main():
    failures, accepted, n = [], [], 0
    for n, (label, text) in enumerate(cases(), 1):
        path = write(f"case{n}.toml", text)
        p = subprocess.run([OSC, "check", path], capture_output=True, text=True, errors="replace")
        if p.returncode not in (0, 2):
            failures.append(f"check {label}: exit {p.returncode}: {p.stderr.strip()[-300:]}")
        elif p.returncode == 2 and "error" not in p.stderr:
            failures.append(f"check {label}: exit 2 without a message")
        elif p.returncode == 0:
            accepted.append((label, path, text))
    print(f"{n} mutated run files through check: {len(accepted)} accepted, {n - len(accepted)} refused")

    sample = random.Random(23).sample(accepted, min(12, len(accepted)))
    ran = 0
    for label, path, text in sample:
        out = os.path.join(WORK, "run-" + os.path.basename(path))
        try:
            p = subprocess.run([OSC, "run", path, "-o", out, "-q"], capture_output=True, text=True,
                               errors="replace", timeout=8)
        except subprocess.TimeoutExpired:
            print(f"  run {label}: slow (stopped after 8 s)")
            continue
        ran += 1
        if p.returncode < 0 or p.returncode not in (0, 1, 2):
            failures.append(f"run {label}: exit {p.returncode}: {p.stderr.strip()[-300:]}")
            continue
        if p.returncode in (1, 2):
            print(f"  run {label}: exit {p.returncode}: {p.stderr.strip()[-200:]}")
            if "error" not in p.stderr:
                failures.append(f"run {label}: exit {p.returncode} with nothing on stderr")
            continue
        with h5py.File(os.path.join(out, "results.h5"), "r") as f:
            for name in ("E_trans", "E_rot", "E_pot"):
                x = f["timeseries/" + name][()]
                if not np.all(np.isfinite(x)):
                    failures.append(f"run {label}: finished (exit 0) with non-finite {name}")
    print(f"{ran} of {len(sample)} sampled accepted files ran to an exit status")
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
