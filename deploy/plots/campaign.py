"""Campaign plots from quadlab's DIR/cases.csv: per weight set, the cost J, the peak attitude
deviation from the undelayed run and the stable/unstable verdict against the injected delay,
one line per group, law, jitter, loss and repetition, with each law's theoretical delay margin
drawn as a vertical line.

Input: DIR/cases.csv (services/lab/campaign.cc, columns in docs/latency_lab.md). Output:
DIR/campaign_<weights>.png (or --out DIR).
"""

import math
import os

from . import common

NUMERIC = ["delay_ms", "cost", "max_attitude_deviation", "converging", "theory_margin_ms"]
TEXT = ["group", "law", "weights", "jitter", "loss", "rep"]
LAWS = ("classic", "modified")
# (axes id, y label, column, y scale)
PANELS = (
    ("cost", "cost J of eq. (19)", "cost", "log"),
    ("deviation", "peak |x_I - x_I,ref|_inf [rad, rad/s]", "max_attitude_deviation", "log"),
    ("verdict", "converging (1 stable, 0 unstable)", "converging", "linear"),
)
STYLE = {"classic": dict(linestyle="-", marker="o", markersize=3, linewidth=1.5),
         "modified": dict(linestyle="--", marker="x", markersize=4, linewidth=1.0)}


def series(rows, weights):
    """{(group, law, jitter, loss, rep): rows sorted by delay} for one weight set, keys sorted."""
    out = {}
    for r in rows:
        if r["weights"] == weights:
            out.setdefault((r["group"], r["law"], r["jitter"], r["loss"], r["rep"]), []).append(r)
    for key in out:
        out[key].sort(key=lambda r: r["delay_ms"])
    return dict(sorted(out.items()))


def theory(rows, weights):
    """{law: theoretical margin [ms]} (finite margins only)."""
    out = {}
    for r in rows:
        if r["weights"] == weights and math.isfinite(r["theory_margin_ms"]):
            out.setdefault(r["law"], r["theory_margin_ms"])
    return dict(sorted(out.items()))


def load(cases_dir):
    path = os.path.join(cases_dir, "cases.csv")
    if not os.path.isdir(cases_dir):
        raise common.PlotError(f"'{cases_dir}': no such folder (expected quadlab --out)")
    # inf is a legitimate margin (no crossover): read that column as text, then convert.
    data = common.read_csv(path, [c for c in NUMERIC if c != "theory_margin_ms"],
                           TEXT + ["theory_margin_ms"])
    if not data["weights"]:
        raise common.PlotError(f"'{path}': no data rows")
    rows = []
    for i in range(len(data["weights"])):
        row = {c: data[c][i] for c in data}
        try:
            row["theory_margin_ms"] = float(row["theory_margin_ms"])
        except ValueError:
            raise common.PlotError(f"'{path}' line {i + 2}, column theory_margin_ms: "
                                   f"'{row['theory_margin_ms']}' is not a number") from None
        if math.isnan(row["theory_margin_ms"]):
            raise common.PlotError(f"'{path}' line {i + 2}, column theory_margin_ms: nan")
        rows.append(row)
    return rows


def plot_weight_set(rows, weights, out_dir, check):
    lines = series(rows, weights)
    margins = theory(rows, weights)
    fig, axes = common.new_figure(len(PANELS), 1, 10.0, 10.0, sharex=True)
    for ax, (gid, ylabel, column, scale) in zip(axes, PANELS):
        ax.set_gid(gid)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        for i, ((group, law, jitter, loss, rep), pts) in enumerate(lines.items()):
            label = f"{group} {law}"
            if jitter != "none" or loss != "none":
                label += f" jitter={jitter} loss={loss}"
            if rep != "0":
                label += f" rep={rep}"
            line, = ax.plot([p["delay_ms"] for p in pts], [p[column] for p in pts],
                            color=f"C{i % 10}", label=label, **STYLE.get(law, {}))
            line.set_gid(f"{group}/{law}/{jitter}/{loss}/{rep}")
        for law, m in margins.items():
            line = ax.axvline(m, color="k", linestyle=":" if law == "classic" else "-.",
                              linewidth=1.0, label=f"theoretical margin {law} ({m:.3g} ms)")
            line.set_gid(f"theory/{law}")
        if scale == "log":
            # symlog: linear below 1e-3, so that the undelayed run's zero deviation is drawn
            ax.set_yscale("symlog", linthresh=1e-3)
            ax.set_ylim(bottom=0)
        else:
            ax.set_ylim(-0.1, 1.1)
    axes[0].legend(loc="best", fontsize=7)
    axes[0].set_title(f"Campaign, weight set {weights}: cost, peak deviation and verdict "
                      f"against injected delay")
    axes[-1].set_xlabel("injected delay [ms]")
    fig.tight_layout()
    return common.save(fig, os.path.join(out_dir, f"campaign_{weights}.png"), check)


def plot(cases_dir, out_dir=None, check=False):
    """Writes one PNG per weight set of DIR/cases.csv; returns their paths."""
    rows = load(cases_dir)
    out_dir = out_dir or cases_dir
    os.makedirs(out_dir, exist_ok=True)
    names = sorted({r["weights"] for r in rows})
    return [plot_weight_set(rows, w, out_dir, check) for w in names]
