"""The paper's Figures 2-4 (angles, angular velocities, controls against time) from the CSVs of
sdre_experiment: one figure per weight set, classic and modified SDRE overlaid.

Input: DIR/<weights>_classic.csv and DIR/<weights>_modified.csv (columns t, x1..x12, u1..u4,
see services/experiment/main.cc). Output: DIR/<weights>.png (or --out DIR).
"""

import os

from . import common

LAWS = ("classic", "modified")
# Classic wide and pale, modified thin and dashed on top: both stay visible where they agree.
STYLE = {"classic": dict(linestyle="-", linewidth=3.0, alpha=0.45),
         "modified": dict(linestyle="--", linewidth=1.2, alpha=1.0)}
# (axes id, y label, [(column, name)]); state order of eq. (75).
PANELS = (
    ("angles", "angle [rad]", [("x7", "phi"), ("x9", "theta"), ("x11", "psi")]),
    ("rates", "angular velocity [rad/s]",
     [("x8", "phi_dot"), ("x10", "theta_dot"), ("x12", "psi_dot")]),
    ("thrust", "u1 [N]", [("u1", "u1")]),
    ("torques", "u2, u3 [N]; u4 [N m]", [("u2", "u2"), ("u3", "u3"), ("u4", "u4")]),
)
COLUMNS = ["t"] + [c for _, _, cols in PANELS for c, _ in cols]


def weight_sets(csv_dir):
    """Weight-set names with both laws' CSVs in csv_dir, sorted. Raises PlotError when the
    folder is missing, holds none, or holds one law of a set without the other."""
    if not os.path.isdir(csv_dir):
        raise common.PlotError(f"'{csv_dir}': no such folder (expected sdre_experiment --out)")
    found = {}
    for name in os.listdir(csv_dir):
        for law in LAWS:
            suffix = f"_{law}.csv"
            if name.endswith(suffix) and len(name) > len(suffix):
                found.setdefault(name[: -len(suffix)], set()).add(law)
    if not found:
        raise common.PlotError(f"'{csv_dir}': no <weights>_classic.csv / <weights>_modified.csv "
                               f"files (run sdre_experiment --out {csv_dir})")
    for w, laws in sorted(found.items()):
        if len(laws) != len(LAWS):
            (missing,) = set(LAWS) - laws
            raise common.PlotError(f"'{csv_dir}': {w}_{missing}.csv is missing (both laws are "
                                   f"needed for weight set {w})")
    return sorted(found)


def plot_weight_set(csv_dir, weights, out_dir, check):
    data = {law: common.read_csv(os.path.join(csv_dir, f"{weights}_{law}.csv"), COLUMNS)
            for law in LAWS}
    for law in LAWS:
        if not data[law]["t"]:
            raise common.PlotError(f"'{os.path.join(csv_dir, f'{weights}_{law}.csv')}': "
                                   f"no data rows")
    fig, axes = common.new_figure(len(PANELS), 1, 10.0, 11.0, sharex=True)
    for ax, (gid, ylabel, cols) in zip(axes, PANELS):
        ax.set_gid(gid)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        for i, (column, name) in enumerate(cols):
            for law in LAWS:
                line, = ax.plot(data[law]["t"], data[law][column], color=f"C{i}",
                                label=f"{name} {law}", **STYLE[law])
                line.set_gid(f"{column}/{law}")
        ax.legend(loc="best", fontsize=8, ncol=len(cols))
    axes[0].set_title(f"Weight set {weights}: classic SDRE (wide, pale) and modified SDRE (dashed)")
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    return common.save(fig, os.path.join(out_dir, f"{weights}.png"), check)


def plot(csv_dir, out_dir=None, check=False):
    """Writes one PNG per weight set; returns their paths."""
    names = weight_sets(csv_dir)
    out_dir = out_dir or csv_dir
    os.makedirs(out_dir, exist_ok=True)
    return [plot_weight_set(csv_dir, w, out_dir, check) for w in names]
