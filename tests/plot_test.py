"""`vfkit run --plot` and `vfkit plot` on a fixture file whose frame and fixture names are not
the paper's (tests/data/plot_other_names.json): every figure is written and shows something.

usage: plot_test.py VFKIT CONFIG WORK_DIR   (run by ctest `plot_test` with Debian's python3)
"""
import json
import pathlib
import shutil
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402
import numpy as np  # noqa: E402

FIGURES = ["trajectories.png", "errors.png", "objective.png", "solve_time.png"]
failures = []


def check(condition, what):
    print(("ok   " if condition else "FAIL ") + what)
    if not condition:
        failures.append(what)


def vfkit(*args):
    done = subprocess.run([VFKIT, *map(str, args)], capture_output=True, text=True)
    return done.returncode, done.stdout, done.stderr


def check_figures(folder):
    for name in FIGURES:
        png = folder / name
        check(png.is_file(), f"{png} exists")
        if not png.is_file():
            continue
        size = png.stat().st_size
        check(size > 20_000, f"{png}: {size} bytes > 20 kB")
        image = mpimg.imread(png)
        rgb = (image[..., :3] * 255).round().astype(np.uint8).reshape(-1, 3)
        colours = len(np.unique(rgb, axis=0))
        # A blank or text-only figure has a handful of colours; curves, legends and
        # anti-aliased lines give hundreds.
        check(colours > 50, f"{png}: {colours} distinct colours > 50")
        background = np.mean(np.all(rgb == 255, axis=1))
        check(background < 0.98, f"{png}: {100 * (1 - background):.1f} % of the pixels drawn")


VFKIT, CONFIG, WORK = sys.argv[1], pathlib.Path(sys.argv[2]), pathlib.Path(sys.argv[3])
shutil.rmtree(WORK, ignore_errors=True)
run_dir = WORK / "run"

rc, out, err = vfkit("run", CONFIG, "--out", run_dir, "--quiet", "--plot")
check(rc == 0, f"vfkit run --plot exits 0 (got {rc}; stderr: {err.strip()})")
check((run_dir / "assembly.json").is_file(), "the run folder holds a copy of the fixture file")
check(json.loads((run_dir / "assembly.json").read_text()) == json.loads(CONFIG.read_text()),
      "assembly.json is the fixture file")
summary = json.loads((run_dir / "summary.json").read_text())
check([f["name"] for f in summary["fixtures"]] == ["groove", "floor", "pivot"],
      f"the summary names the constrained fixtures: {[f['name'] for f in summary['fixtures']]}")
check_figures(run_dir)

rc, out, err = vfkit("run", CONFIG, "--out", run_dir, "--quiet")
check(rc == 2 and "--out" in err and "not empty" in err and "--force" in err,
      f"vfkit run refuses a non-empty folder without --force (exit {rc}: {err.strip()})")
rc, out, err = vfkit("run", CONFIG, "--out", run_dir, "--quiet", "--force")
check(rc == 0, f"vfkit run --force replaces the run (exit {rc})")
check(not (run_dir / "errors.png").exists(), "--force removed the previous run's figures")
rc, out, err = vfkit("run", run_dir / "assembly.json", "--out", run_dir, "--quiet", "--force")
check(rc == 0 and (run_dir / "assembly.json").is_file(),
      f"a run folder's own assembly.json re-runs into it with --force (exit {rc}: {err.strip()})")

plots = WORK / "figures"
rc, out, err = vfkit("plot", run_dir, "--out", plots)
check(rc == 0, f"vfkit plot exits 0 (got {rc}; stderr: {err.strip()})")
check(sorted(pathlib.Path(line).name for line in out.split()) == sorted(FIGURES),
      f"vfkit plot prints the files it wrote: {out.split()}")
check_figures(plots)

(WORK / "empty").mkdir()
rc, out, err = vfkit("plot", WORK / "empty")
check(rc == 2 and str(WORK / "empty") in err and "trace.csv" in err,
      f"vfkit plot on a folder that is not a run: exit 2 naming it (exit {rc}: {err.strip()})")
rc, out, err = vfkit("plot", WORK / "no_such_folder")
check(rc == 2 and "no_such_folder" in err, f"vfkit plot on a missing folder: exit 2 ({rc})")

if failures:
    sys.exit(f"{len(failures)} check(s) failed")
