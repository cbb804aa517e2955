#!/usr/bin/env python3
"""Plots `vfkit bench --json` rows: median solve time per solver against N (Table III)."""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


# The paper's Table III (whole cycle, LSI and SQP on a Pentium IV), drawn beside a
# port-and-path run for reference.
PAPER_LSI = [(4, 2268.0), (8, 4122.5), (16, 7284.2), (32, 14354.9)]
PAPER_SQP = 9401.7


def main(data_file, out_png):
    rows = json.load(open(data_file))["rows"]
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, solver in enumerate(sorted({r["solver"] for r in rows})):
        colour = colours[i % len(colours)]
        linear = sorted((r["hyperplanes"], r["median_us"]) for r in rows
                        if r["solver"] == solver and r["form"] == "linear")
        if linear:
            ax.plot([n for n, _ in linear], [t for _, t in linear], "o-", color=colour,
                    label=f"{solver} linear")
        nonlinear = [r["median_us"] for r in rows if r["solver"] == solver and r["form"] == "nonlinear"]
        if nonlinear:
            ax.axhline(nonlinear[0], linestyle="--", color=colour, label=f"{solver} nonlinear")
    if any("port_and_path" in r.get("problem", "") for r in rows):
        ax.plot([n for n, _ in PAPER_LSI], [t for _, t in PAPER_LSI], "s:", color="grey",
                label="paper: LSI, Pentium IV")
        ax.axhline(PAPER_SQP, linestyle="-.", color="grey", label="paper: SQP, Pentium IV")
    ax.set_xlabel("hyperplanes N per constraint")
    ax.set_ylabel("median solve time (us)")
    ax.set_yscale("log")
    ax.set_title("vfkit bench: solve time per cycle")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.0, 0.5))
    fig.tight_layout()
    fig.savefig(out_png, dpi=120)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
