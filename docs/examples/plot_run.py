#!/usr/bin/env python3
"""Plot a closed-loop run of a fixture assembly with the vfkit Python module.

    PYTHONPATH=build/python python3 docs/examples/plot_run.py tests/python/arm.json \
        --force 3,-2,0 --cycles 300 --output run.png

Runs `cycles` cycles of q += dq under a constant user force (N, input frame) and writes a PNG:
the path of every task frame in the base x-y plane, each fixture's nominal error and slack,
and the solve time per cycle.
"""
import argparse

import matplotlib

matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import vfkit  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("assembly", help="fixture assembly JSON file")
    parser.add_argument("--force", default="3,-2,0", help="user force FX,FY,FZ (N)")
    parser.add_argument("--cycles", type=int, default=300)
    parser.add_argument("--output", default="run.png")
    args = parser.parse_args()

    force = [float(v) for v in args.force.split(",")]
    if len(force) != 3:
        parser.error("--force: expected 3 comma-separated numbers")
    controller = vfkit.Controller(args.assembly)
    trace = controller.run(args.cycles, np.array(force + [0.0, 0.0, 0.0]))
    t_ms = trace["t"] * 1e3

    fig, (path, error, timing) = plt.subplots(1, 3, figsize=(15, 4.5))
    for i, name in enumerate(trace["frames"]):
        p = trace["frame_position"][:, i, :]
        path.plot(p[:, 0], p[:, 1], label=name)
        path.plot(p[0, 0], p[0, 1], "o", color="black")
    path.set(xlabel="x (m)", ylabel="y (m)", title="task frames (base x-y)")
    path.axis("equal")
    path.legend()

    for i, name in enumerate(trace["fixtures"]):
        error.plot(t_ms, trace["nominal_error"][:, i], label=f"{name}: nominal error")
        if np.any(trace["slack"][:, i] > 0):
            error.plot(t_ms, trace["slack"][:, i], "--", label=f"{name}: slack")
    error.set(xlabel="t (ms)", ylabel="region units (m or rad)", title="fixtures")
    error.legend()

    timing.plot(t_ms, trace["solve_time_us"])
    timing.set(xlabel="t (ms)", ylabel="solve time (us)",
               title=f"{controller.assembly.solver}: median {np.median(trace['solve_time_us']):.1f} us")
    failed = np.flatnonzero(~trace["ok"])
    if failed.size:
        timing.plot(t_ms[failed], trace["solve_time_us"][failed], "rx", label="not ok")
        timing.legend()

    fig.suptitle(f"{controller.assembly.name}: {args.cycles} cycles, force {force} N")
    fig.tight_layout()
    fig.savefig(args.output, dpi=100)
    print(f"wrote {args.output}: {int(trace['ok'].sum())}/{len(trace['ok'])} cycles ok")


if __name__ == "__main__":
    main()
