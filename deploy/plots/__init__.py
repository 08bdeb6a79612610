"""Plots of this project's CSV outputs (matplotlib, Agg backend).

One module per figure kind: experiment (the paper's Figures 2-4 from sdre_experiment's CSVs),
run_report (a monitor run log exported by quad_runlog csv). common holds the CSV reader, the
figure saver and the --check sidecar. deploy/plot.py is the command line.
"""
