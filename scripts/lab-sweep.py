#!/usr/bin/env python3
"""Issue 9's sweep: the main job (configs/campaigns/paper.toml on configs/benches/sim.toml, the lab
preset) over seeds and bench-key overrides, tabulated against the issue's targets.

  scripts/lab-sweep.py [--seeds N] [--first S] [--exe PATH] [section.key=value ...] [-- set2 ...]

A `section.key=value` sets that key of configs/benches/sim.toml (e.g. sensor.sim.optics.mount_z_deg=0.1);
`--` separates parameter sets, each run over the seeds. Not part of the test suite (a study, ~2 s a
seed). Prints one row per seed and, per set, the mean +- sample std with the targets beside.
"""
import os
import re
import sqlite3
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
PAPER_BEFORE = [0.048, 0.047, 0.048, 0.048, 0.050, 0.056]
PAPER_AFTER = [0.027, 0.027, 0.028, 0.029, 0.031, 0.036]
FIELDS = ["0", "0.5", "2", "4", "6", "8"]


def bench_text(base, overrides):
    lines = base.split("\n")
    for key, value in overrides:
        section, name = key.rsplit(".", 1)
        start = next((i for i, l in enumerate(lines) if l.strip() == f"[{section}]"), None)
        if start is None:
            sys.exit(f"no section [{section}] in the bench file")
        end = next((i for i in range(start + 1, len(lines)) if lines[i].startswith("[")), len(lines))
        for i in range(start + 1, end):
            if re.match(rf"{re.escape(name)}\s*=", lines[i]):
                lines[i] = f"{name} = {value}"
                break
        else:
            lines.insert(start + 1, f"{name} = {value}")
    return "\n".join(lines)


def run(exe, text, tmp):
    bench = os.path.join(tmp, "bench.toml")
    db = os.path.join(tmp, "s.sqlite")
    if os.path.exists(db):
        os.remove(db)
    with open(bench, "w") as f:
        f.write(text)
    out = subprocess.run([exe, "run", os.path.join(ROOT, "configs/campaigns/paper.toml"), "--bench", bench,
                          "--db", db, "--quiet"], capture_output=True, text=True)
    if out.returncode != 0:
        return None, out.stderr[-400:] + out.stdout[-400:]
    session = out.stdout.strip().split("\n")[-1].split()[-1]
    ana = subprocess.run([exe, "analyse", session, "--db", db], capture_output=True, text=True).stdout
    f = parse(ana)
    f["rejected"] = rejected_frames(db)
    return f, ana


def rejected_frames(db):
    """Frames the sampler skipped (saturated, touching the window edge, blended): the events say
    'N frame(s) with ...'."""
    with sqlite3.connect(db) as con:
        rows = con.execute("SELECT message FROM events WHERE kind IN ('saturated', 'flagged_star')").fetchall()
    return sum(int(m.split()[0]) for (m,) in rows if m.split()[0].isdigit())


def parse(text):
    f = {"before": [], "after": []}
    for l in text.split("\n"):
        m = re.match(r"\s+(center-x|field-x@\S+)\s+\*?\s*x\s+\S+\s+\S+\s+\S+\s+\|\s+(\S+)\s+(\S+)\s+(\S+) %", l)
        if m:
            f["before"].append(float(m.group(2)))
            f["after"].append(float(m.group(3)))
            if m.group(1) == "center-x":
                f["impr"] = float(m.group(4))
        m = re.match(r"\s+random-error .*: x (\S+) px, y (\S+) px", l)
        if m:
            f["rx"], f["ry"] = float(m.group(1)), float(m.group(2))
        m = re.match(r"\s+before compensation\s+(\S+)\s+(\S+)\s+(\S+)", l)
        if m:
            f["acc_b"] = float(m.group(3))
            f["acc_bx"], f["acc_by"] = float(m.group(1)), float(m.group(2))
        m = re.match(r"\s+after compensation\s+(\S+)\s+(\S+)\s+(\S+)", l)
        if m:
            f["acc_a"] = float(m.group(3))
        m = re.match(r"\s+center-y \*\s+y\s+\S+\s+\S+\s+\S+\s+\|\s+(\S+)\s+(\S+)", l)
        if m:
            f["yb"], f["ya"] = float(m.group(1)), float(m.group(2))
    return f


def misses(f):
    bad = []
    for i in range(6):
        if abs(f["before"][i] - PAPER_BEFORE[i]) > 0.004:
            bad.append(f"b{FIELDS[i]}")
        if abs(f["after"][i] - PAPER_AFTER[i]) > 0.004:
            bad.append(f"a{FIELDS[i]}")
    if not 35 <= f["impr"] <= 52:
        bad.append("impr")
    if not (0.0032 <= f["rx"] <= 0.0040 and 0.0032 <= f["ry"] <= 0.0040):
        bad.append("rand")
    if abs(f["acc_b"] - 4.1) > 0.7:
        bad.append("accB")
    if abs(f["acc_a"] - 2.8) > 0.7:
        bad.append("accA")
    if f.get("rejected", 0) > 0:
        bad.append("rejected")
    return bad


def row(label, f):
    cells = " ".join(f"{b:.4f}/{a:.4f}" for b, a in zip(f["before"], f["after"]))
    return (f"{label:>10} {cells} | {f['impr']:5.1f}% | y {f.get('yb', 0):.4f}/{f.get('ya', 0):.4f} | "
            f"rnd {f['rx']:.5f}/{f['ry']:.5f} | acc {f['acc_b']:.2f}\"/{f['acc_a']:.2f}\" "
            f"(x,y before {f.get('acc_bx', 0):.2f}/{f.get('acc_by', 0):.2f}) | rej {f.get('rejected', 0):g} | "
            f"miss: {' '.join(misses(f)) or '-'}")


def main():
    args = sys.argv[1:]
    seeds, first, exe = 5, 20130421, os.path.join(ROOT, "build/release/bench/starbench")
    sets, cur = [], []
    i = 0
    while i < len(args):
        a = args[i]
        if a == "--seeds":
            seeds = int(args[i + 1]); i += 1
        elif a == "--first":
            first = int(args[i + 1]); i += 1
        elif a == "--exe":
            exe = args[i + 1]; i += 1
        elif a == "--":
            sets.append(cur); cur = []
        else:
            k, v = a.split("=", 1)
            cur.append((k, v))
        i += 1
    sets.append(cur)
    base = open(os.path.join(ROOT, "configs/benches/sim.toml")).read()
    print("  " + " ".join(f"{x:>13}" for x in FIELDS) + "  (before/after, px)")
    print(f"{'paper':>10} " + " ".join(f"{b:.4f}/{a:.4f}" for b, a in zip(PAPER_BEFORE, PAPER_AFTER)) +
          " |  43.8% | rnd 0.0036 | acc 4.10\"/2.80\"")
    with tempfile.TemporaryDirectory() as tmp:
        for overrides in sets:
            print("set:", " ".join(f"{k}={v}" for k, v in overrides) or "(sim.toml as is)")
            all_f = []
            for s in range(seeds):
                seed = first + s
                text = bench_text(base, overrides + [("bench.seed", str(seed))])
                f, raw = run(exe, text, tmp)
                if f is None or len(f["before"]) != 6 or "acc_a" not in f:
                    print(f"{seed:>10} FAILED: {raw}")
                    continue
                all_f.append(f)
                print(row(str(seed), f), flush=True)
            if len(all_f) < 2:
                continue
            mean = {"before": [statistics.mean(f["before"][i] for f in all_f) for i in range(6)],
                    "after": [statistics.mean(f["after"][i] for f in all_f) for i in range(6)]}
            sd = {"before": [statistics.stdev(f["before"][i] for f in all_f) for i in range(6)],
                  "after": [statistics.stdev(f["after"][i] for f in all_f) for i in range(6)]}
            for k in ["impr", "rx", "ry", "acc_b", "acc_a", "acc_bx", "acc_by", "yb", "ya", "rejected"]:
                mean[k] = statistics.mean(f[k] for f in all_f)
                sd[k] = statistics.stdev(f[k] for f in all_f)
            print(row("mean", mean))
            print(row("sd", sd).split("| miss")[0])


if __name__ == "__main__":
    main()
