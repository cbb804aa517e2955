#!/usr/bin/env python3
"""Plots `vfkit bench --json` rows: median solve time per solver against N (Table III)."""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(data_file, out_png):
    rows = json.load(open(data_file))["rows"]
    fig, ax = plt.subplots(figsize=(6, 4))
    for solver in sorted({r["solver"] for r in rows}):
        linear = sorted((r["hyperplanes"], r["median_us"]) for r in rows
                        if r["solver"] == solver and r["form"] == "linear")
        if linear:
            ax.plot([n for n, _ in linear], [t for _, t in linear], "o-", label=f"{solver} linear")
        nonlinear = [r["median_us"] for r in rows if r["solver"] == solver and r["form"] == "nonlinear"]
        if nonlinear:
            ax.axhline(nonlinear[0], linestyle="--", label=f"{solver} nonlinear")
    ax.set_xlabel("hyperplanes N per constraint")
    ax.set_ylabel("median solve time (us)")
    ax.set_yscale("log")
    ax.set_title("vfkit bench: solve time per cycle")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out_png, dpi=120)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
