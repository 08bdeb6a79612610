"""CSV reading, figure saving and the --check sidecar shared by every figure kind."""

import csv
import json
import math
import os

DPI = 100


def pyplot():
    """matplotlib.pyplot on the Agg backend, imported on first use: inputs are checked first,
    so that a bad input is reported without the import's second or so."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


class PlotError(Exception):
    """Bad or missing input: the message names the file and what is wrong."""


def read_csv(path, numeric, text=()):
    """Reads a CSV file with a header row.

    numeric: columns parsed as finite floats; text: columns kept as strings. Every listed column
    must be in the header. Returns {column: list}. Raises PlotError naming the file, the row and
    the column when the file is missing, has no header, lacks a column, or holds a value that
    is not a finite number. An empty value in a numeric column is an error too.
    """
    if not os.path.isfile(path):
        raise PlotError(f"'{path}': no such file")
    try:
        with open(path, newline="", encoding="utf-8") as f:
            reader = csv.reader(f)
            try:
                header = next(reader)
            except StopIteration:
                raise PlotError(f"'{path}': empty file (expected a header row)") from None
            missing = [c for c in list(numeric) + list(text) if c not in header]
            if missing:
                raise PlotError(f"'{path}': missing column(s) {', '.join(missing)} "
                                f"(header: {','.join(header)})")
            index = {c: header.index(c) for c in list(numeric) + list(text)}
            out = {c: [] for c in index}
            for row_number, row in enumerate(reader, start=2):
                if len(row) != len(header):
                    raise PlotError(f"'{path}' line {row_number}: {len(row)} fields, "
                                    f"the header has {len(header)}")
                for c in numeric:
                    v = row[index[c]]
                    try:
                        x = float(v)
                    except ValueError:
                        x = math.nan
                    if not math.isfinite(x):
                        raise PlotError(f"'{path}' line {row_number}, column {c}: '{v}' is not "
                                        f"a finite number")
                    out[c].append(x)
                for c in text:
                    out[c].append(row[index[c]])
    except (OSError, UnicodeDecodeError, csv.Error) as e:
        raise PlotError(f"'{path}': cannot read: {e}") from None
    return out


def new_figure(rows, cols=1, width_in=10.0, height_in=8.0, sharex=False):
    fig, axes = pyplot().subplots(rows, cols, figsize=(width_in, height_in), dpi=DPI, sharex=sharex,
                             squeeze=False)
    return fig, [ax for row in axes for ax in row]


def _series(ax):
    """What each axes draws, read back from its artists (so the sidecar is what is plotted)."""
    lines = [{"gid": line.get_gid(), "label": line.get_label(),
              "x": [float(v) for v in line.get_xdata()],
              "y": [float(v) for v in line.get_ydata()]} for line in ax.get_lines()]
    spans = []
    for patch in ax.patches:
        if patch.get_gid():
            xs = [float(p[0]) for p in patch.get_xy()]
            spans.append({"gid": patch.get_gid(), "x0": min(xs), "x1": max(xs)})
    return {"gid": ax.get_gid(), "title": ax.get_title(), "xlabel": ax.get_xlabel(),
            "ylabel": ax.get_ylabel(), "lines": lines, "spans": spans}


def save(fig, path, check):
    """Writes the PNG; with check, also <path>.json: the pixel size and every line and span."""
    try:
        fig.savefig(path, dpi=DPI)
    except OSError as e:
        raise PlotError(f"cannot write '{path}': {e}") from None
    if check:
        width, height = fig.get_size_inches() * DPI
        side = {"png": os.path.basename(path), "width_px": int(round(width)),
                "height_px": int(round(height)), "axes": [_series(ax) for ax in fig.axes]}
        try:
            with open(path + ".json", "w", encoding="utf-8") as f:
                json.dump(side, f)
        except OSError as e:
            raise PlotError(f"cannot write '{path}.json': {e}") from None
    pyplot().close(fig)
    return path
