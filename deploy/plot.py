#!/usr/bin/python3
"""Draws this project's figures as PNG (matplotlib, Agg backend; Debian's python3-matplotlib).

  plot.py experiment CSV_DIR [--out DIR]
      The paper's Figures 2-4 from sdre_experiment's CSVs: DIR/<weights>.png per weight set.
  plot.py campaign DIR [--out DIR]
      Campaign plots from quadlab's DIR/cases.csv: DIR/campaign_<weights>.png per weight set
      (cost, peak deviation and verdict against injected delay, theoretical margin drawn).
  plot.py run LOG --out DIR [--quad-runlog BIN]
  plot.py run --csv-dir CSV_DIR --out DIR
      Run report from a monitor run log: DIR/run_timeline.png and DIR/run_latency.png. LOG is
      exported first with `quad_runlog csv LOG DIR/csv`.

--check also writes <png>.json beside each PNG: its pixel size and every line and span exactly
as handed to matplotlib (tests compare them with the CSVs). Exit status: 0 on success, 1 on a
missing or bad input or an unwritable output, 2 on bad usage.
"""

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def default_quad_runlog():
    build = os.environ.get("BUILD_DIR", os.path.join(ROOT, "build"))
    return os.path.join(build, "services", "monitor", "quad_runlog")


def parse(argv):
    parser = argparse.ArgumentParser(
        prog="plot.py", description=__doc__,
        epilog="Details: docs/services.md (Plots).",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="kind", required=True, metavar="{experiment,campaign,run}")
    e = sub.add_parser("experiment", help="the paper's Figures 2-4 from sdre_experiment's CSVs",
                       description="One PNG per weight set (angles, angular velocities, "
                       "controls against time; classic and modified SDRE overlaid) from "
                       "CSV_DIR/<weights>_classic.csv and <weights>_modified.csv.")
    e.add_argument("csv_dir", metavar="CSV_DIR", help="sdre_experiment --out folder")
    e.add_argument("--out", metavar="DIR", help="output folder (default: CSV_DIR)")
    e.add_argument("--check", action="store_true", help="also write <png>.json (plotted data)")
    c = sub.add_parser("campaign", help="campaign plots from quadlab's cases.csv",
                       description="One PNG per weight set (cost, peak attitude deviation and "
                       "the stable/unstable verdict against the injected delay, per group and "
                       "law, with the theoretical delay margin) from DIR/cases.csv.")
    c.add_argument("cases_dir", metavar="DIR", help="quadlab --out folder")
    c.add_argument("--out", metavar="DIR", help="output folder (default: DIR)")
    c.add_argument("--check", action="store_true", help="also write <png>.json (plotted data)")
    r = sub.add_parser("run", help="run report from a monitor run log",
                       description="run_timeline.png (attitude and controls with swaps, "
                       "failsafe periods and loop events) and run_latency.png (loop latency "
                       "and solve time CDFs per law) from a quad_monitor run log.")
    src = r.add_mutually_exclusive_group(required=True)
    src.add_argument("log", metavar="LOG", nargs="?", help="run log written by quad_monitor --log")
    src.add_argument("--csv-dir", metavar="CSV_DIR",
                     help="an existing `quad_runlog csv` export instead of LOG")
    r.add_argument("--out", metavar="DIR", required=True, help="output folder")
    r.add_argument("--quad-runlog", metavar="BIN", default=default_quad_runlog(),
                   help="quad_runlog executable (default: $BUILD_DIR or build/, "
                   "services/monitor/quad_runlog)")
    r.add_argument("--vehicle", type=int, metavar="ID",
                   help="vehicle id (needed when the log holds several)")
    r.add_argument("--check", action="store_true", help="also write <png>.json (plotted data)")
    return parser.parse_args(argv)


def main(argv):
    args = parse(argv)
    from plots import campaign, common, experiment, run_report
    try:
        if args.kind == "experiment":
            written = experiment.plot(args.csv_dir, args.out, args.check)
        elif args.kind == "campaign":
            written = campaign.plot(args.cases_dir, args.out, args.check)
        else:
            os.makedirs(args.out, exist_ok=True)
            csv_dir = args.csv_dir
            if csv_dir is None:
                csv_dir = os.path.join(args.out, "csv")
                run_report.export(args.log, csv_dir, args.quad_runlog)
            written = run_report.plot(csv_dir, args.out, args.vehicle, args.check)
    except common.PlotError as e:
        print(f"plot.py: error: {e}", file=sys.stderr)
        return 1
    except OSError as e:
        print(f"plot.py: error: {e}", file=sys.stderr)
        return 1
    except ImportError as e:
        print(f"plot.py: error: {e} (Debian's python3-matplotlib, installed by "
              f"deploy/install_deps.sh, is for /usr/bin/python3; this is {sys.executable})",
              file=sys.stderr)
        return 1
    for path in written:
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
