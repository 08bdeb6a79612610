"""Run report from a monitor run log, read through its CSV export (quad_runlog csv LOG DIR):

  run_timeline.png  attitude (phi, theta, psi), u1 and u2..u4 applied by the plant against the
                    plant's simulated time, swap events as vertical lines, failsafe periods
                    shaded, and a row of marks: late controls, missing controls, state deadline
                    misses.
  run_latency.png   CDFs per law of the plant's loop latency and of the controller's solve time.

Inputs (quad_runlog csv): states.csv, loop_samples.csv, plant_reports.csv, events.csv.
"""

import os
import subprocess

from . import common

STATE_FLAG_FAILSAFE = 1  # idl/vehicle_state.idl
LAWS = ("classic", "modified")
TIMELINE_PANELS = (
    ("attitude", "angle [rad]", [("x7", "phi"), ("x9", "theta"), ("x11", "psi")]),
    ("thrust", "u1 applied [N]", [("u1", "u1")]),
    ("torques", "u2, u3 [N]; u4 [N m]", [("u2", "u2"), ("u3", "u3"), ("u4", "u4")]),
)
# Rows of the marks axes: (gid, label, y).
MARKS = (("late", "late control", 0), ("missing", "missing control", 1),
         ("deadline", "state deadline miss", 2))


def export(log, csv_dir, quad_runlog):
    """Runs quad_runlog csv LOG CSV_DIR; raises PlotError with its message when it fails."""
    if not os.path.isfile(log):
        raise common.PlotError(f"'{log}': no such run log")
    try:
        r = subprocess.run([quad_runlog, "csv", log, csv_dir], capture_output=True, text=True,
                           timeout=300)
    except OSError as e:
        raise common.PlotError(f"cannot run '{quad_runlog}': {e} (build quad_runlog_cli or "
                               f"pass --quad-runlog)") from None
    if r.returncode != 0:
        raise common.PlotError(f"quad_runlog csv '{log}' failed (exit {r.returncode}): "
                               f"{r.stderr.strip()}")


def load(csv_dir, vehicle):
    """Reads the export; returns the one vehicle's rows. Raises PlotError when a file or column
    is missing or bad, when no state is recorded, or when several vehicles are and none is
    chosen."""
    if not os.path.isdir(csv_dir):
        raise common.PlotError(f"'{csv_dir}': no such folder (expected quad_runlog csv output)")
    p = lambda name: os.path.join(csv_dir, name)  # noqa: E731
    states = common.read_csv(p("states.csv"),
                             ["vehicle_id", "seq", "sim_time_s", "flags"] +
                             [c for _, _, cols in TIMELINE_PANELS for c, _ in cols])
    loops = common.read_csv(p("loop_samples.csv"),
                            ["vehicle_id", "seq", "loop_latency_ns", "solve_time_ns", "late"],
                            ["controller"])
    reports = common.read_csv(p("plant_reports.csv"),
                              ["vehicle_id", "report_index", "controls_missing",
                               "deadline_misses", "sim_time_s"])
    events = common.read_csv(p("events.csv"), [], ["type", "vehicle_id", "from_controller",
                                                   "to_controller", "since_seq"])
    ids = sorted(set(states["vehicle_id"]))
    if not ids:
        raise common.PlotError(f"'{p('states.csv')}': no state recorded")
    if vehicle is None:
        if len(ids) > 1:
            raise common.PlotError(f"'{csv_dir}': states of vehicles "
                                   f"{', '.join(str(int(i)) for i in ids)}: choose one with "
                                   f"--vehicle")
        vehicle = ids[0]
    elif float(vehicle) not in ids:
        raise common.PlotError(f"'{p('states.csv')}': no state of vehicle {vehicle} (recorded: "
                               f"{', '.join(str(int(i)) for i in ids)})")
    vehicle = float(vehicle)

    def rows(table, key_cols):
        keep = [i for i, v in enumerate(table["vehicle_id"]) if float(v) == vehicle]
        return {c: [table[c][i] for i in keep] for c in key_cols}

    states = rows(states, list(states))
    order = sorted(range(len(states["seq"])), key=lambda i: states["seq"][i])
    states = {c: [v[i] for i in order] for c, v in states.items()}
    reports = rows(reports, list(reports))
    order = sorted(range(len(reports["report_index"])), key=lambda i: reports["report_index"][i])
    reports = {c: [v[i] for i in order] for c, v in reports.items()}
    loops = rows(loops, list(loops))
    swaps = [i for i, t in enumerate(events["type"])
             if t == "swap" and events["vehicle_id"][i] and
             float(events["vehicle_id"][i]) == vehicle]
    swaps = [{"from": events["from_controller"][i], "to": events["to_controller"][i],
              "since_seq": float(events["since_seq"][i])} for i in swaps]
    return states, loops, reports, swaps


def seq_timer(states):
    """seq -> plant simulated time [s]: the recorded state's time, else seq * dt with dt from the
    last recorded state (the monitor may record every n-th state only)."""
    by_seq = dict(zip(states["seq"], states["sim_time_s"]))
    last_seq, last_t = states["seq"][-1], states["sim_time_s"][-1]
    dt = last_t / last_seq if last_seq > 0 else 0.0
    return lambda seq: by_seq[seq] if seq in by_seq else seq * dt


def failsafe_spans(states):
    """[(t0, t1)]: runs of states flagged failsafe; a flagged state n held the failsafe input
    over [t_prev, t_n], t_prev the previous recorded state's time."""
    spans, start = [], None
    t, flags = states["sim_time_s"], states["flags"]
    for i in range(len(t)):
        on = int(flags[i]) & STATE_FLAG_FAILSAFE
        if on and start is None:
            start = t[i - 1] if i > 0 else t[i]
        if start is not None and (not on or i == len(t) - 1):
            spans.append((start, t[i] if on else t[i - 1]))
            start = None
    return spans


def increments(reports, column):
    """Simulated times [s] of the plant reports where a cumulative counter grew."""
    out, previous = [], 0.0
    for value, t in zip(reports[column], reports["sim_time_s"]):
        if value > previous:
            out.append(t)
        previous = max(previous, value)
    return out


def mark_times(states, loops, reports):
    at = seq_timer(states)
    return {"late": [at(s) for s, late in zip(loops["seq"], loops["late"]) if late == 1],
            "missing": increments(reports, "controls_missing"),
            "deadline": increments(reports, "deadline_misses")}


def _mark_events(ax, swaps, at, spans, legend):
    for k, swap in enumerate(swaps):
        line = ax.axvline(at(swap["since_seq"]), color="k", linestyle=":", linewidth=1.2,
                          label="swap" if legend and k == 0 else "_nolegend_")
        line.set_gid(f"swap:{swap['from']}->{swap['to']}")
    for k, (t0, t1) in enumerate(spans):
        patch = ax.axvspan(t0, t1, color="red", alpha=0.15,
                           label="failsafe" if legend and k == 0 else "_nolegend_")
        patch.set_gid("failsafe")


def timeline(states, loops, reports, swaps, out_dir, check):
    fig, axes = common.new_figure(len(TIMELINE_PANELS) + 1, 1, 11.0, 10.0, sharex=True)
    at, spans = seq_timer(states), failsafe_spans(states)
    t = states["sim_time_s"]
    for k, (ax, (gid, ylabel, cols)) in enumerate(zip(axes, TIMELINE_PANELS)):
        ax.set_gid(gid)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        for i, (column, name) in enumerate(cols):
            line, = ax.plot(t, states[column], color=f"C{i}", linewidth=1.2, label=name)
            line.set_gid(column)
        _mark_events(ax, swaps, at, spans, legend=(k == 0))
        ax.legend(loc="upper right", fontsize=8, ncol=len(cols) + 2)
    marks_ax = axes[-1]
    marks_ax.set_gid("marks")
    marks_ax.set_ylabel("loop events")
    times = mark_times(states, loops, reports)
    for gid, label, y in MARKS:
        line, = marks_ax.plot(times[gid], [y] * len(times[gid]), linestyle="none", marker="|",
                              markersize=12, color="C3", label=label)
        line.set_gid(gid)
    _mark_events(marks_ax, swaps, at, spans, legend=False)
    totals = {"late": len(times["late"]),
              "missing": int(max(reports["controls_missing"], default=0)),
              "deadline": int(max(reports["deadline_misses"], default=0))}
    marks_ax.set_yticks([y for _, _, y in MARKS],
                        [f"{label}: {totals[gid]}" for gid, label, _ in MARKS])
    marks_ax.set_ylim(-0.7, len(MARKS) - 0.3)
    marks_ax.set_xlabel("plant simulated time [s]")
    axes[0].set_title(f"Run report: {len(t)} states, {len(swaps)} swaps, {len(spans)} failsafe "
                      f"periods; laws: " + ", ".join(f"{s['from']}->{s['to']}" for s in swaps))
    fig.tight_layout()
    return common.save(fig, os.path.join(out_dir, "run_timeline.png"), check)


def cdf(values):
    """(sorted values, i/n for i = 1..n)."""
    xs = sorted(values)
    n = len(xs)
    return xs, [(i + 1) / n for i in range(n)]


def percentile(xs_sorted, q):
    """Nearest-rank percentile of sorted values (q in (0, 100])."""
    k = max(0, min(len(xs_sorted) - 1, int(-(-q * len(xs_sorted) // 100)) - 1))
    return xs_sorted[k]


def latency(loops, out_dir, check):
    fig, axes = common.new_figure(1, 2, 12.0, 5.0)
    panels = (("loop_latency", "loop_latency_ns", "loop latency [us] (state published -> its "
               "control received, plant clock)"),
              ("solve_time", "solve_time_ns", "solve time [us] (the law's compute())"))
    for ax, (gid, column, xlabel) in zip(axes, panels):
        ax.set_gid(gid)
        ax.set_xlabel(xlabel)
        ax.set_ylabel("fraction of samples")
        ax.grid(True, which="both", alpha=0.3)
        any_positive = False
        for i, law in enumerate(LAWS):
            values = [v / 1e3 for v, c in zip(loops[column], loops["controller"]) if c == law]
            xs, ys = cdf(values)
            label = (f"{law}: n={len(xs)}, p50={percentile(xs, 50):.1f}, "
                     f"p99={percentile(xs, 99):.1f}" if xs else f"{law}: no samples")
            line, = ax.step(xs, ys, where="post", color=f"C{i}", label=label)
            line.set_gid(law)
            any_positive = any_positive or any(x > 0 for x in xs)
        if any_positive:
            ax.set_xscale("log")
        ax.legend(loc="lower right", fontsize=8)
    fig.suptitle("Loop latency and solve time per law (CDF of the plant's loop samples)")
    fig.tight_layout()
    return common.save(fig, os.path.join(out_dir, "run_latency.png"), check)


def plot(csv_dir, out_dir, vehicle=None, check=False):
    """Writes run_timeline.png and run_latency.png into out_dir; returns their paths."""
    states, loops, reports, swaps = load(csv_dir, vehicle)
    os.makedirs(out_dir, exist_ok=True)
    return [timeline(states, loops, reports, swaps, out_dir, check),
            latency(loops, out_dir, check)]
