#!/usr/bin/python3
"""Force against penetration of a soft band, measured in closed loop (docs/experiments.md).

For each stiffness K and loop period T, runs `vfkit run` on a copy of the soft-floor example
(configs/examples/soft_floor_stiffness.json: a band 2 mm deep above a floor, pushed into with a
constant force F) until it settles, and plots the penetration past the preferred boundary
against F beside the spring law F / K, which the band follows up to its outer edge.

    /usr/bin/python3 tools/plot_stiffness.py build/bin/vfkit -o docs/figures/stiffness.png
"""

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TEMPLATE = os.path.join(ROOT, "configs", "examples", "soft_floor_stiffness.json")


def settled_penetration(vfkit, template, stiffness, period, force, form, work):
    """The penetration (m) past the preferred boundary at the end of a 3 s push of `force` N."""
    config = json.loads(json.dumps(template))
    floor = config["fixtures"][0]
    floor["constraint"]["stiffness"] = stiffness
    floor["constraint"]["form"] = form
    config["solver"]["plugin"] = "qp" if form == "linear" else "sqp"
    config["period"] = period
    # The tip starts on the preferred boundary, and the push lasts six time constants of the
    # spring's approach, 1 / (K k) s (k: the input's force gain).
    floor["params"]["point"] = [0, 0, floor["constraint"]["preferred"]]
    config["scenario"]["duration"] = max(3.0, 6.0 / (stiffness * config["input"]["force_gain"]))
    # +z of the Steady-Hand's tool-tip frame points down, into the floor.
    config["scenario"]["force"]["wrench"] = [0, 0, force, 0, 0, 0]
    # The template names its robot by plugin (no relative file paths): it runs from anywhere.
    path = os.path.join(work, "assembly.json")
    with open(path, "w") as f:
        json.dump(config, f)
    out = os.path.join(work, "run")
    subprocess.run([vfkit, "run", path, "--out", out, "--force"], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(os.path.join(out, "trace.csv")) as f:
        rows = list(csv.DictReader(f))
    error = float(rows[-1][floor["name"] + "_error"])
    return error - floor["constraint"]["preferred"], rows[-1]


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("vfkit", help="the vfkit program (build/bin/vfkit)")
    parser.add_argument("-o", "--out", default="stiffness.png", help="PNG to write")
    parser.add_argument("--form", default="linear", choices=["linear", "nonlinear"])
    args = parser.parse_args(argv)
    with open(TEMPLATE) as f:
        template = json.load(f)
    band = template["fixtures"][0]["constraint"]
    depth = band["limit"] - band["preferred"]
    stiffnesses = [100.0, 500.0, 2000.0]
    periods = [1e-3, 0.03]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    colors = ["tab:blue", "tab:orange", "tab:green"]
    with tempfile.TemporaryDirectory() as work:
        for stiffness, color in zip(stiffnesses, colors):
            edge_force = stiffness * depth
            forces = [edge_force * x for x in (0.1, 0.3, 0.5, 0.7, 0.9, 1.2, 1.5)]
            ax.plot([0, depth * 1e3, depth * 1e3], [0, edge_force, 1.6 * edge_force], color=color,
                    lw=1, label="F = K x penetration, then the wall; K = %g N/m" % stiffness)
            for period, marker in zip(periods, ["o", "x"]):
                pen = [settled_penetration(args.vfkit, template, stiffness, period, F, args.form,
                                           work)[0] for F in forces]
                ax.plot([p * 1e3 for p in pen], forces, marker, color=color, ms=6, mfc="none",
                        label="measured, K = %g N/m, T = %g ms" % (stiffness, period * 1e3))
    ax.axvline(depth * 1e3, color="k", ls="--", lw=0.8)
    ax.text(depth * 1e3, 0.2, "outer edge (limit) ", ha="right", fontsize=8)
    ax.set_xlabel("penetration past the preferred boundary (mm)")
    ax.set_ylabel("push F (N)")
    ax.set_title("A soft band of stiffness K, %s form, at 1 ms and 30 ms" % args.form)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print("wrote", args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
