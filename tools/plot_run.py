#!/usr/bin/python3
"""Figures of `vfkit run` traces (the paper's Figures 5-8), as PNG files.

usage:
  plot_run.py trajectories RUN_DIR [RUN_DIR2] -o fig8.png      Figure 8: tip, handle and shaft
                                                               point against path and port
  plot_run.py normal_force SOFT_DIR HARD_DIR -o fig6.png -e fig7.png
                                                               Figures 6 and 7: handle objective
                                                               and error against normal force
  plot_run.py planar LINEAR_DIR [NONLINEAR_DIR] -o fig5.png    Figure 5: the planar arm and its
                                                               joint 3 for both forms

RUN_DIR holds trace.csv and summary.json as `vfkit run --out RUN_DIR` writes them. Needs
python3-matplotlib (Debian), drawn with the Agg backend (no display).
"""
import argparse
import csv
import json
import math
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

MM = 1e3


def load(run_dir):
    run_dir = pathlib.Path(run_dir)
    with open(run_dir / "trace.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    cols = {k: [] for k in rows[0].keys()} if rows else {}
    for r in rows:
        for k, v in r.items():
            try:
                cols[k].append(float(v))
            except ValueError:
                cols[k].append(v)
    summary = json.loads((run_dir / "summary.json").read_text())
    assembly = json.loads(pathlib.Path(summary["assembly"]).read_text())
    return cols, summary, assembly


def title_of(summary):
    return pathlib.Path(summary["assembly"]).stem.replace("_", " ")


def sinusoid_points(fixture, n=600):
    s = fixture["params"]["sinusoid"]
    a, w = s["amplitude"], s["wavelength"]
    phase = s.get("phase", 0.0)
    xs = [s["start"] + (s["end"] - s["start"]) * k / (n - 1) for k in range(n)]
    return xs, [a * math.sin(2 * math.pi * x / w + phase) for x in xs]


def fixture_named(assembly, primitive):
    for f in assembly["fixtures"]:
        if f["primitive"] == primitive:
            return f
    return None


def trajectories(run_dirs, out):
    fig, axes = plt.subplots(1, len(run_dirs), figsize=(5.2 * len(run_dirs), 4.6), squeeze=False)
    for ax, run_dir in zip(axes[0], run_dirs):
        cols, summary, assembly = load(run_dir)
        curve = fixture_named(assembly, "follow_curve")
        port = fixture_named(assembly, "port")
        if curve:
            xs, ys = sinusoid_points(curve)
            ax.plot([x * MM for x in xs], [y * MM for y in ys], color="0.75", lw=4,
                    label="path (sinusoid)", zorder=1)
        ax.plot([v * MM for v in cols["tip_x"]], [v * MM for v in cols["tip_y"]], color="C0",
                lw=1.2, label="tool tip", zorder=3)
        ax.plot([v * MM for v in cols["handle_x"]], [v * MM for v in cols["handle_y"]],
                color="C2", lw=1.2, label="handle", zorder=2)
        if "shaft_x" in cols:
            ax.plot([v * MM for v in cols["shaft_x"]], [v * MM for v in cols["shaft_y"]],
                    color="C3", lw=1.5, label="shaft point closest to port", zorder=4)
        if port:
            p = port["params"]["port"]
            r = port["constraint"].get("limit", port["constraint"]["preferred"])
            ax.plot([p[0] * MM], [p[1] * MM], "k+", ms=10, label="port (30 mm above)")
            ax.add_patch(plt.Circle((p[0] * MM, p[1] * MM), r * MM, fill=False, ls="--",
                                    color="k", lw=0.8))
        ax.set_xlabel("x (mm), base frame")
        ax.set_ylabel("y (mm), base frame")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, lw=0.3)
        ws = (curve or port)["constraint"].get("slack_weight", 0.0)
        ax.set_title(f"{title_of(summary)}\n(w_s = {ws:g}), projected on the x-y plane",
                     fontsize=9)
        ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def normal_force(run_dirs, out_objective, out_error):
    runs = [load(d) for d in run_dirs]
    for out, what in ((out_objective, "objective"), (out_error, "error")):
        fig, axes = plt.subplots(1, len(runs), figsize=(5.2 * len(runs), 4.0), squeeze=False)
        for ax, (cols, summary, assembly) in zip(axes[0], runs):
            force = [math.sqrt(fx * fx + fy * fy + fz * fz)
                     for fx, fy, fz in zip(cols["force_x"], cols["force_y"], cols["force_z"])]
            curve = fixture_named(assembly, "follow_curve")
            ws = curve["constraint"].get("slack_weight", 0.0)
            if what == "objective":
                hand = next(f["name"] for f in assembly["fixtures"]
                            if f["primitive"] == "follow_input")
                # m^2 -> um^2
                ax.plot(force, [v * 1e12 for v in cols[hand + "_objective"]], color="C0")
                ax.set_ylabel("handle objective ||J dq - dx_d||^2 (um^2)")
            else:
                for f, color in ((curve, "C0"), (fixture_named(assembly, "port"), "C3")):
                    if not f:
                        continue
                    c = f["constraint"]
                    ax.plot(force, [v * MM for v in cols[f["name"] + "_error"]], color=color,
                            label=f"{f['name']} error ({f['primitive']})")
                    ax.axhline(c["preferred"] * MM, color=color, ls=":", lw=0.8)
                    ax.axhline(c.get("limit", c["preferred"]) * MM, color=color, ls="--", lw=0.8)
                ax.set_ylabel("error on the true kinematics (mm)")
                ax.legend(fontsize=7)
            ax.set_xlabel("force on the handle normal to the path (N)")
            ax.grid(True, lw=0.3)
            note = "\ndotted: preferred radius, dashed: limit" if what == "error" else ""
            ax.set_title(f"{title_of(summary)} (w_s = {ws:g}){note}", fontsize=9)
        fig.tight_layout()
        fig.savefig(out, dpi=110)
        plt.close(fig)


def planar_arm(q, links):
    xs, ys, th, x, y = [0.0], [0.0], 0.0, 0.0, 0.0
    for qi, li in zip(q, links):
        th += qi
        x += li * math.cos(th)
        y += li * math.sin(th)
        xs.append(x)
        ys.append(y)
    return xs, ys


def planar(run_dirs, out):
    fig, (ax_arm, ax_j3) = plt.subplots(1, 2, figsize=(10.5, 4.6))
    for k, run_dir in enumerate(run_dirs):
        cols, summary, assembly = load(run_dir)
        links = assembly["robot"]["params"]["links"]
        names = [c for c in cols if c.startswith("q_")]
        form = fixture_named(assembly, "stay_on_point")["constraint"]["form"]
        color = "C0" if form == "linear" else "C1"
        n = len(cols["time"])
        for i in range(0, n, max(1, n // 6)):
            xs, ys = planar_arm([cols[c][i] for c in names], links)
            ax_arm.plot(xs, ys, "-o", color=color, ms=2, lw=0.8, alpha=0.35 + 0.65 * i / n)
        ax_arm.plot(cols["tip_x"], cols["tip_y"], color=color, lw=1.2, label=f"tip, {form}")
        ax_j3.plot([v * MM for v in cols["joint3_x"]], [v * MM for v in cols["joint3_y"]],
                   color=color, lw=1.2, label=f"joint 3, {form}")
        fx = fixture_named(assembly, "stay_on_point")
        p, r = fx["params"]["point"], fx["constraint"]["preferred"]
        if k == 0:
            ax_j3.add_patch(plt.Circle((p[0] * MM, p[1] * MM), r * MM, fill=False, color="k",
                                       lw=0.8, label="tolerance (5 mm)"))
            ax_j3.add_patch(plt.Rectangle(((p[0] - r) * MM, (p[1] - r) * MM), 2 * r * MM,
                                          2 * r * MM, fill=False, color="C0", ls="--", lw=0.8,
                                          label="linear form (cube section)"))
    ax_arm.set_aspect("equal", adjustable="datalim")
    ax_arm.set_xlabel("x (m)")
    ax_arm.set_ylabel("y (m)")
    ax_arm.set_title("(a) planar 6-link arm, joint 3 held to a point", fontsize=9)
    ax_arm.grid(True, lw=0.3)
    ax_arm.legend(fontsize=7)
    ax_j3.set_aspect("equal", adjustable="datalim")
    ax_j3.set_xlabel("x (mm)")
    ax_j3.set_ylabel("y (mm)")
    ax_j3.set_title("(b) joint 3: linear approximation against nonlinear constraint", fontsize=9)
    ax_j3.grid(True, lw=0.3)
    ax_j3.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("figure", choices=["trajectories", "normal_force", "planar"])
    p.add_argument("runs", nargs="+", help="run directories (vfkit run --out)")
    p.add_argument("-o", "--out", required=True, help="PNG to write")
    p.add_argument("-e", "--error-out", help="normal_force: PNG of the error (Figure 7)")
    a = p.parse_args()
    if a.figure == "trajectories":
        trajectories(a.runs, a.out)
    elif a.figure == "normal_force":
        normal_force(a.runs, a.out, a.error_out or a.out.replace(".png", "_error.png"))
    else:
        planar(a.runs, a.out)


if __name__ == "__main__":
    main()
