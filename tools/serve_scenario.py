#!/usr/bin/env python3
"""A simulated robot that drives a fixture file's scenario through `vfkit serve` (docs/serve.md):
the kinematic robot of `vfkit run` (q <- q_next each period, the scenario's wrench at k * period),
over the wire with the standard-library client. Writes a CSV of time, q and the statuses, and
with --compare checks it against a `vfkit run` trace.csv (the largest joint difference).

    build/bin/vfkit serve configs/port_and_path.json &
    tools/serve_scenario.py configs/port_and_path.json --server 127.0.0.1:47000 --out serve.csv
    build/bin/vfkit run configs/port_and_path.json --out run && \\
        tools/serve_scenario.py configs/port_and_path.json --compare run/trace.csv

Profiles constant, ramp and piecewise (the `samples` profile is not read here). --pace sends
each state on the period's clock (time.sleep: expect late states on a loaded machine), as a
robot would; by default the next state goes as soon as the answer arrives.
"""

import argparse
import csv
import json
import math
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "client", "python"))
from vfkit_client import Client  # noqa: E402


def knots(force):
    """The profile's knots [(time, wrench)], as runner.h defines them."""
    kind = force["profile"]
    if kind == "constant":
        return [(0.0, force["wrench"])]
    if kind == "ramp":
        return [(force.get("start", 0.0), force["from"]), (force.get("end", 0.0), force["to"])]
    if kind == "piecewise":
        return [(p["time"], p["wrench"]) for p in force["points"]]
    sys.exit(f"serve_scenario: profile '{kind}' is not supported here")


def wrench_at(ks, t):
    """ForceProfile::at: linear between knots, constant outside them (the same arithmetic)."""
    if not t > ks[0][0]:
        return list(ks[0][1])
    if t >= ks[-1][0]:
        return list(ks[-1][1])
    i = next(i for i, k in enumerate(ks) if t < k[0])
    (ta, wa), (tb, wb) = ks[i - 1], ks[i]
    u = (t - ta) / (tb - ta)
    return [a + u * (b - a) for a, b in zip(wa, wb)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("fixture")
    ap.add_argument("--server", default="127.0.0.1:47000")
    ap.add_argument("--duration", type=float, help="s (default: the scenario's)")
    ap.add_argument("--out", help="CSV of time, q, link and cycle status per cycle")
    ap.add_argument("--compare", help="a vfkit run trace.csv: print the largest |q - q_run|")
    ap.add_argument("--pace", action="store_true",
                    help="send state k at k periods after the first, as a robot would (default: "
                         "as fast as the answers come)")
    args = ap.parse_args()
    doc = json.load(open(args.fixture))
    period = doc.get("period", 1e-3)
    scenario = doc["scenario"]
    duration = args.duration or scenario["duration"]
    cycles = max(1, math.ceil(duration / period - 1e-9))
    ks = knots(scenario["force"])
    q = list(doc["robot"]["q0"])
    host, port = args.server.rsplit(":", 1)
    client = Client((host, int(port)), timeout=1.0)
    rows, holds = [], 0
    start = time.monotonic()
    for k in range(cycles):
        if args.pace:
            time.sleep(max(0.0, start + k * period - time.monotonic()))
        command = client.cycle(q, wrench_at(ks, k * period))
        link = command.link if command else "no_answer"
        rows.append([k * period] + list(q) + [link, command.cycle_status if command else ""])
        if link != "ok":
            holds += 1
            continue
        q = command.q_next
    print(f"serve_scenario: {cycles} cycles, {holds} holds")
    print(f"serve_scenario: final q {json.dumps(q)}")
    if args.out:
        with open(args.out, "w", newline="") as f:
            csv.writer(f).writerows([["time"] + [f"q{j}" for j in range(len(q))] +
                                     ["link", "cycle_status"]] + rows)
    if args.compare:
        with open(args.compare) as f:
            reader = csv.reader(f)
            header = next(reader)
            first = next(i for i, c in enumerate(header) if c.startswith("q_"))
            worst = 0.0
            for row, mine in zip(reader, rows):
                for j in range(len(q)):
                    worst = max(worst, abs(float(row[first + j]) - mine[1 + j]))
        print(f"serve_scenario: largest |q - q_run| = {worst:.3g}")
        return 0 if worst <= 1e-12 and holds == 0 else 1
    return 0 if holds == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
