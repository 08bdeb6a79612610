#!/usr/bin/python3
"""Writes a synthetic `quad_runlog csv` export into DIR for the run-report plot tests: one
vehicle, every 10th of 2000 states recorded out of order, two failsafe periods (one running to
the last state), two swaps, late loop samples and growing plant counters; plus states of a
second vehicle id (plotted only with --vehicle). Headers are those of services/monitor/
runlog_main.cc.

Usage: make_run_csv.py DIR
"""

import os
import random
import sys


def write(path, header, rows):
    with open(path, "w", encoding="utf-8") as f:
        f.write(header + "\n")
        for r in rows:
            f.write(",".join(str(v) for v in r) + "\n")


def main(out):
    os.makedirs(out, exist_ok=True)
    rnd = random.Random(7)
    xs = ",".join(f"x{i}" for i in range(1, 13))
    us = ",".join(f"u{i}" for i in range(1, 5))
    states = []
    for vehicle, n_states in ((1, 200), (2, 5)):
        for k in range(n_states):
            seq = 10 * k
            failsafe = 500 <= seq <= 700 or seq >= 1900
            x = [repr(rnd.uniform(-1, 1)) for _ in range(12)]
            u = [repr(rnd.uniform(-1, 1)) for _ in range(4)]
            states.append([1000 + seq, vehicle, seq, repr(seq * 1e-3), 5000 + seq] + x + u +
                          [seq - 1 if seq else 0, 1 if failsafe else 0, 0, 0])
    rnd.shuffle(states)  # the monitor's order is not the seq order
    write(os.path.join(out, "states.csv"),
          f"monitor_time_ns,vehicle_id,seq,sim_time_s,stamp_ns,{xs},{us},answered_seq,flags,"
          f"source_time_ns,reception_time_ns", states)
    loops = []
    for seq in range(0, 2000):
        law = "modified" if 600 <= seq < 1300 else "classic"
        late = 1 if seq % 97 == 0 else 0
        loops.append([2000 + seq, 1, seq // 100, seq, rnd.randint(80_000, 900_000), 0,
                      rnd.randint(500, 30_000), law, late])
    write(os.path.join(out, "loop_samples.csv"),
          "monitor_time_ns,vehicle_id,report_index,seq,loop_latency_ns,control_one_way_ns,"
          "solve_time_ns,controller,late", loops)
    reports = []
    missing = deadline = 0
    for i in range(20):
        missing += 2 if i in (3, 11) else 0
        deadline += 1 if i in (5, 11, 19) else 0
        reports.append([3000 + i, 1, i, 100, 100 * (i + 1), 0, 0, missing, 0, 0, 0, 0, 0, 0, 0,
                        deadline, repr((100 * i + 99) * 1e-3), 0, 0, 0])
    reports.reverse()
    write(os.path.join(out, "plant_reports.csv"),
          "monitor_time_ns,vehicle_id,report_index,samples,cycles,controls_on_time,"
          "controls_late,controls_missing,controls_duplicate,controls_rejected,"
          "samples_dropped,failsafe_entries,failsafe_cycles,failsafe_active,overruns,"
          "deadline_misses,sim_time_s,source_time_ns,reception_time_ns,dds_deadline_misses",
          reports)
    write(os.path.join(out, "events.csv"),
          "monitor_time_ns,type,vehicle_id,kind,from_controller,to_controller,since_seq,"
          "law_generation,request_id,duration_s,cost,peak_attitude_deviation_rad,samples,"
          "count,detail",
          [[4000, "swap", 1, "", "classic", "modified", 600, 0, 11, "", "", "", "", "", ""],
           [4001, "event", 1, "seq_gap", "", "", "", "", "", "", "", "", "", 3, "\"a, b\""],
           [4002, "swap", 1, "", "modified", "classic", 1305, 0, 12, "", "", "", "", "", ""]])


if __name__ == "__main__":
    if len(sys.argv) != 2 or sys.argv[1] in ("-h", "--help"):
        print(__doc__)
        sys.exit(0 if len(sys.argv) == 2 else 2)
    main(sys.argv[1])
