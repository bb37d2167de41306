"""Speed of the lab's flight loop against a bare ``fdm.run()`` loop, in the same process.

Flies the same 120 s manoeuvre (an elevator 3-2-1-1 then a rudder doublet, from a trim at
4000 ft, 100 KCAS) on the c172p:

* **lab**: ``lab.flight.fly.fly`` recording the ~20-channel ``"basic"`` set at 120 Hz (every step)
  and converting it to a FlightRecord;
* **bare**: a Python loop that writes the same precomputed command history to the same
  properties and calls ``fdm.run()``, recording nothing.

The two alternate for ``--repeats`` rounds (machines here are noisy); the medians and their ratio
(lab/bare steps per second; target >= 0.8) are printed as one JSON object.

    python benchmarks/bench_fly.py [--repeats 5] [--duration-s 120]
"""
from __future__ import annotations

import argparse
import json
import math
import statistics
import time

import numpy as np

from lab import units as U
from lab.flight.aircraft import Aircraft
from lab.flight.controls import angle_to_command, surface_map
from lab.flight.fly import Input, fly
from lab.flight.trim import FlightCondition, trim
from lab.signals import Doublet, Multistep3211


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--duration-s", type=float, default=120.0)
    args = ap.parse_args()

    ac = Aircraft.load("c172p")
    cond = FlightCondition(4000 * U.FT_TO_M, V_cas_m_s=100 * U.KT_TO_M_S)
    inputs = [Input("elevator", Multistep3211(math.radians(1.0), start_s=2.0, unit_width_s=0.7)),
              Input("rudder", Doublet(math.radians(2.0), start_s=60.0, width_s=1.0))]
    trim(ac, cond)
    f = ac.fdm
    dt = f.get_delta_t()
    n = int(round(args.duration_s / dt))
    sm = surface_map(ac)
    t_cmd = np.arange(n) * dt
    hist = {}
    for i in inputs:
        prop = sm.command[i.channel]
        hist[prop] = (f[prop] + angle_to_command(sm, i.channel, i.signal(t_cmd))).tolist()

    def bare() -> float:
        trim(ac, cond)
        setters = [(ac.node(p).set_double_value, h) for p, h in hist.items()]
        run = f.run
        t0 = time.perf_counter()
        for k in range(n):
            for s, h in setters:
                s(h[k])
            run()
        return n / (time.perf_counter() - t0)

    def lab() -> tuple[float, int]:
        tr_ = trim(ac, cond)
        t0 = time.perf_counter()
        rec = fly(ac, tr_, inputs, args.duration_s, channels="basic")
        return n / (time.perf_counter() - t0), len(rec.channels)

    bare_sps, lab_sps, ratios = [], [], []
    n_channels = 0
    for _ in range(args.repeats):
        b = bare()
        l, n_channels = lab()
        bare_sps.append(b)
        lab_sps.append(l)
        ratios.append(l / b)
    out = {
        "benchmark": "fly_c172p_120s", "aircraft": "c172p", "duration_s": args.duration_s,
        "steps": n, "sim_rate_hz": 1 / dt, "record_rate_hz": 1 / dt, "recorded_channels": n_channels,
        "repeats": args.repeats,
        "bare_steps_per_s_median": statistics.median(bare_sps),
        "lab_steps_per_s_median": statistics.median(lab_sps),
        "ratio_median": statistics.median(ratios), "ratio_min": min(ratios), "ratio_max": max(ratios),
        "target_ratio": 0.8,
        "real_time_factor_lab": statistics.median(lab_sps) * dt,
    }
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
