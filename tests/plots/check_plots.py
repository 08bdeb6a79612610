#!/usr/bin/python3
"""Checks the figures of deploy/plot.py against the CSVs they were drawn from.

  check_plots.py experiment CSV_DIR [--sets N]
  check_plots.py run CSV_DIR OUT_DIR [--swaps N]
  check_plots.py campaign CASES_DIR [--sets N]

For every PNG: it exists, starts with the PNG signature and an IHDR chunk whose width and
height are the figure's (from the <png>.json sidecar that plot.py --check writes). For every
line and span of the sidecar: its data equals what this script computes from the CSVs on its
own (exact float equality, no pixel comparison), and no expected line is missing or extra.
Exit status 0 when everything holds, 1 with the first difference otherwise.
"""

import argparse
import csv
import json
import os
import struct
import sys


class Mismatch(Exception):
    pass


def table(path):
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    return rows


def png_size(path):
    with open(path, "rb") as f:
        head = f.read(33)
    if len(head) < 33 or head[:8] != b"\x89PNG\r\n\x1a\n":
        raise Mismatch(f"{path}: no PNG signature")
    length, kind = struct.unpack(">I4s", head[8:16])
    if kind != b"IHDR" or length != 13:
        raise Mismatch(f"{path}: first chunk is {kind!r} (length {length}), not IHDR")
    width, height = struct.unpack(">II", head[16:24])
    return width, height


def sidecar(png):
    if not os.path.isfile(png):
        raise Mismatch(f"{png}: not written")
    with open(png + ".json", encoding="utf-8") as f:
        side = json.load(f)
    width, height = png_size(png)
    if (width, height) != (side["width_px"], side["height_px"]) or width < 100 or height < 100:
        raise Mismatch(f"{png}: IHDR {width}x{height}, figure {side['width_px']}x"
                       f"{side['height_px']}")
    return {ax["gid"]: ax for ax in side["axes"] if ax["gid"]}


def expect_lines(png, ax, expected):
    """expected: {gid: (x, y)}; every gid-tagged line of ax must be one of them, and all of
    them must be there."""
    got = {line["gid"]: (line["x"], line["y"]) for line in ax["lines"] if line["gid"]}
    if set(got) != set(expected):
        raise Mismatch(f"{png} axes {ax['gid']}: lines {sorted(got)}, expected {sorted(expected)}")
    for gid, (x, y) in expected.items():
        for name, a, b in (("x", got[gid][0], x), ("y", got[gid][1], y)):
            if len(a) != len(b):
                raise Mismatch(f"{png} axes {ax['gid']} line {gid}: {len(a)} {name} values "
                               f"plotted, {len(b)} in the CSV")
            for i, (u, v) in enumerate(zip(a, b)):
                if u != v:
                    raise Mismatch(f"{png} axes {ax['gid']} line {gid}: {name}[{i}] = {u!r} "
                                   f"plotted, {v!r} in the CSV")


def check_experiment(csv_dir, sets):
    names = sorted(n[: -len("_classic.csv")] for n in os.listdir(csv_dir)
                   if n.endswith("_classic.csv"))
    if sets is not None and len(names) != sets:
        raise Mismatch(f"{csv_dir}: {len(names)} weight sets, expected {sets}")
    panels = {"angles": ["x7", "x9", "x11"], "rates": ["x8", "x10", "x12"], "thrust": ["u1"],
              "torques": ["u2", "u3", "u4"]}
    for w in names:
        png = os.path.join(csv_dir, f"{w}.png")
        axes = sidecar(png)
        data = {law: table(os.path.join(csv_dir, f"{w}_{law}.csv"))
                for law in ("classic", "modified")}
        for gid, columns in panels.items():
            expected = {f"{c}/{law}": ([float(r["t"]) for r in rows], [float(r[c]) for r in rows])
                        for c in columns for law, rows in data.items()}
            expect_lines(png, axes[gid], expected)
    return len(names)


def check_campaign(cases_dir, sets):
    """Every weight set of cases.csv: one line per (group, law, jitter, loss, rep) in each panel,
    points sorted by delay, and each law's finite theoretical margin as a vertical line."""
    rows = table(os.path.join(cases_dir, "cases.csv"))
    names = sorted({r["weights"] for r in rows})
    if sets is not None and len(names) != sets:
        raise Mismatch(f"{cases_dir}: {len(names)} weight sets, expected {sets}")
    panels = {"cost": "cost", "deviation": "max_attitude_deviation", "verdict": "converging"}
    for w in names:
        png = os.path.join(cases_dir, f"campaign_{w}.png")
        axes = sidecar(png)
        groups = {}
        for r in rows:
            if r["weights"] == w:
                key = "/".join((r["group"], r["law"], r["jitter"], r["loss"], r["rep"]))
                groups.setdefault(key, []).append(r)
        margins = {}
        for r in rows:
            m = float(r["theory_margin_ms"])
            if r["weights"] == w and m != float("inf"):
                margins.setdefault(r["law"], m)
        for gid, column in panels.items():
            expected = {}
            for key, pts in groups.items():
                pts = sorted(pts, key=lambda r: float(r["delay_ms"]))
                expected[key] = ([float(r["delay_ms"]) for r in pts],
                                 [float(r[column]) for r in pts])
            for law, m in margins.items():
                expected[f"theory/{law}"] = ([m, m], [0.0, 1.0])
            expect_lines(png, axes[gid], expected)
    return len(names)


def check_run(csv_dir, out_dir, swaps_expected):
    states = sorted(table(os.path.join(csv_dir, "states.csv")), key=lambda r: int(r["seq"]))
    loops = table(os.path.join(csv_dir, "loop_samples.csv"))
    reports = sorted(table(os.path.join(csv_dir, "plant_reports.csv")),
                     key=lambda r: int(r["report_index"]))
    swaps = [r for r in table(os.path.join(csv_dir, "events.csv")) if r["type"] == "swap"]
    if swaps_expected is not None and len(swaps) != swaps_expected:
        raise Mismatch(f"{csv_dir}/events.csv: {len(swaps)} swaps, expected {swaps_expected}")
    t = [float(r["sim_time_s"]) for r in states]
    seq_t = {float(r["seq"]): float(r["sim_time_s"]) for r in states}
    dt = t[-1] / float(states[-1]["seq"]) if int(states[-1]["seq"]) > 0 else 0.0

    def at(seq):
        return seq_t.get(seq, seq * dt)

    swap_x = {f"swap:{s['from_controller']}->{s['to_controller']}": [] for s in swaps}
    for s in swaps:
        x = at(float(s["since_seq"]))
        swap_x[f"swap:{s['from_controller']}->{s['to_controller']}"].append([x, x])
    spans, i = [], 0
    while i < len(states):
        if int(states[i]["flags"]) & 1:
            j = i
            while j + 1 < len(states) and int(states[j + 1]["flags"]) & 1:
                j += 1
            spans.append((t[i - 1] if i > 0 else t[i], t[j]))
            i = j + 1
        else:
            i += 1

    png = os.path.join(out_dir, "run_timeline.png")
    axes = sidecar(png)

    def check_events(ax):
        got = {}
        for line in ax["lines"]:
            if line["gid"] and line["gid"].startswith("swap:"):
                got.setdefault(line["gid"], []).append(line["x"])
        if got != swap_x:
            raise Mismatch(f"{png} axes {ax['gid']}: swap lines {got}, expected {swap_x}")
        got_spans = [(s["x0"], s["x1"]) for s in ax["spans"] if s["gid"] == "failsafe"]
        if got_spans != spans:
            raise Mismatch(f"{png} axes {ax['gid']}: failsafe spans {got_spans}, expected "
                           f"{spans}")
        ax = dict(ax)
        ax["lines"] = [line for line in ax["lines"]
                       if not (line["gid"] or "").startswith("swap:")]
        return ax

    for gid, columns in (("attitude", ["x7", "x9", "x11"]), ("thrust", ["u1"]),
                         ("torques", ["u2", "u3", "u4"]), ("marks", [])):
        ax = check_events(axes[gid])
        if gid != "marks":
            expect_lines(png, ax, {c: (t, [float(r[c]) for r in states]) for c in columns})

    def grew(column):
        out, prev = [], 0.0
        for r in reports:
            v = float(r[column])
            if v > prev:
                out.append(float(r["sim_time_s"]))
            prev = max(prev, v)
        return out

    late = [at(float(r["seq"])) for r in loops if r["late"] == "1"]
    marks = {"late": late, "missing": grew("controls_missing"),
             "deadline": grew("deadline_misses")}
    levels = {"late": 0.0, "missing": 1.0, "deadline": 2.0}
    expect_lines(png, check_events(axes["marks"]),
                 {k: (v, [levels[k]] * len(v)) for k, v in marks.items()})

    png = os.path.join(out_dir, "run_latency.png")
    axes = sidecar(png)
    laws = ("classic", "modified")
    other = [r["controller"] for r in loops if r["controller"] not in laws]
    if other:
        raise Mismatch(f"{csv_dir}/loop_samples.csv: controller {other[0]!r} not plotted")
    for gid, column in (("loop_latency", "loop_latency_ns"), ("solve_time", "solve_time_ns")):
        expected = {}
        for law in laws:
            xs = sorted(float(r[column]) / 1e3 for r in loops if r["controller"] == law)
            expected[law] = (xs, [(i + 1) / len(xs) for i in range(len(xs))])
        expect_lines(png, axes[gid], expected)
    return len(states), len(loops), len(swaps), len(spans)


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="kind", required=True)
    e = sub.add_parser("experiment")
    e.add_argument("csv_dir")
    e.add_argument("--sets", type=int)
    c = sub.add_parser("campaign")
    c.add_argument("cases_dir")
    c.add_argument("--sets", type=int)
    r = sub.add_parser("run")
    r.add_argument("csv_dir")
    r.add_argument("out_dir")
    r.add_argument("--swaps", type=int)
    a = p.parse_args(argv)
    try:
        if a.kind == "experiment":
            print(f"check_plots: {check_experiment(a.csv_dir, a.sets)} weight sets match")
        elif a.kind == "campaign":
            print(f"check_plots: {check_campaign(a.cases_dir, a.sets)} campaign figures match")
        else:
            n = check_run(a.csv_dir, a.out_dir, a.swaps)
            print(f"check_plots: run report matches ({n[0]} states, {n[1]} loop samples, "
                  f"{n[2]} swaps, {n[3]} failsafe periods)")
    except (Mismatch, OSError, KeyError, ValueError, json.JSONDecodeError) as ex:
        print(f"check_plots: MISMATCH: {ex}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
