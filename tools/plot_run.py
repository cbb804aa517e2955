#!/usr/bin/python3
"""Figures of `vfkit run` output folders, as PNG files.

usage:
  plot_run.py RUN_DIR [--out DIR]       every figure of one run (what `vfkit plot` runs):
                                        trajectories.png, errors.png, objective.png,
                                        solve_time.png in DIR (default RUN_DIR)
  plot_run.py trajectories RUN_DIR [RUN_DIR...] -o fig8.png
                                        task frames against the fixtures' geometry, base x-y
                                        plane, one panel per run (Figure 8)
  plot_run.py normal_force RUN_DIR [RUN_DIR...] -o fig6.png -e fig7.png
                                        objective and error against the user's force, one
                                        panel per run (Figures 6 and 7)
  plot_run.py planar RUN_DIR [RUN_DIR...] -o fig5.png
                                        a planar arm and its constrained frame, one colour
                                        per run (Figure 5)

RUN_DIR is what `vfkit run --out RUN_DIR` writes: trace.csv, summary.json and assembly.json
(a copy of the fixture file). Every label comes from the run's own fixture file: frame and
fixture names, primitives, regions, slack weights. Needs python3-matplotlib (Debian); drawn
with the Agg backend (no display). Exit status 2 for a folder that is not a run.
"""
import argparse
import csv
import json
import math
import pathlib
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
except ImportError as e:  # pragma: no cover - depends on the interpreter
    sys.exit(f"plot_run.py: {e}; {sys.executable} needs matplotlib and numpy "
             "(Debian: apt install python3-matplotlib, or tools/install_deps.sh)")

MM = 1e3
# Primitives whose error is an angle's sine (unitless); every other built-in one is in metres.
ANGULAR = {"maintain_direction", "rotate_around_line"}
POSITIONAL = {"stay_on_point", "port", "move_along_line", "follow_curve", "stay_above_plane"}
AXES = "xyz"


class NotARun(Exception):
    pass


# ---------------------------------------------------------------------------------------------
# Reading a run


class Run:
    """trace.csv as numpy columns, summary.json and the fixture file of one run folder."""

    def __init__(self, run_dir):
        self.dir = pathlib.Path(run_dir)
        for name in ("trace.csv", "summary.json"):
            if not (self.dir / name).is_file():
                raise NotARun(f"{self.dir}: no {name} (not a `vfkit run` output folder)")
        try:
            self.summary = json.loads((self.dir / "summary.json").read_text())
        except ValueError as e:
            raise NotARun(f"{self.dir / 'summary.json'}: invalid JSON: {e}")
        self.assembly_file = self._find_assembly()
        try:
            self.assembly = json.loads(self.assembly_file.read_text())
        except ValueError as e:
            raise NotARun(f"{self.assembly_file}: invalid JSON: {e}")
        with open(self.dir / "trace.csv", newline="") as f:
            reader = csv.reader(f)
            try:
                header = next(reader)
            except StopIteration:
                raise NotARun(f"{self.dir / 'trace.csv'}: empty file")
            rows = list(reader)
        self.status = []
        self.cols = {}
        if "status" in header:
            k = header.index("status")
            self.status = [r[k] for r in rows]
        for i, name in enumerate(header):
            if name == "status":
                continue
            try:
                self.cols[name] = np.array([float(r[i]) for r in rows])
            except (ValueError, IndexError) as e:
                raise NotARun(f"{self.dir / 'trace.csv'}: column {name}: {e}")
        if not rows:
            raise NotARun(f"{self.dir / 'trace.csv'}: no rows")
        self.time = self.cols["time"]
        self.frames = [f["name"] for f in self.assembly.get("frames", [])]
        self.fixtures = self.assembly.get("fixtures", [])
        # Constrained fixtures as the summary reports them (regions, forms), in file order.
        self.constrained = self.summary.get("fixtures", [])

    def _find_assembly(self):
        if (self.dir / "assembly.json").is_file():
            return self.dir / "assembly.json"
        # Runs written before vfkit run kept a copy: the path it was given.
        given = pathlib.Path(self.summary.get("assembly", ""))
        for candidate in (given, self.dir / given):
            if str(given) and candidate.is_file():
                return candidate
        raise NotARun(f"{self.dir}: no assembly.json, and the summary's assembly "
                      f"'{given}' is not found")

    @property
    def title(self):
        name = self.assembly.get("name") or pathlib.Path(self.summary.get("assembly", "run")).stem
        return str(name)

    def fixture(self, name):
        return next((f for f in self.fixtures if f.get("name") == name), None)

    def frame_xyz(self, frame):
        cols = [f"{frame}_{a}" for a in AXES]
        if not all(c in self.cols for c in cols):
            return None
        return np.vstack([self.cols[c] for c in cols])


def scale_of(primitive):
    """(factor, unit) for a fixture's error and regions."""
    if primitive in ANGULAR:
        return 1.0, "sin(angle)"
    if primitive in POSITIONAL:
        return MM, "mm"
    return 1.0, "fixture units"


def constraint_note(f):
    c = f.get("constraint", {})
    parts = [c.get("form", "")]
    if c.get("form") == "linear" and "hyperplanes" in c:
        parts.append(f"N = {c['hyperplanes']}")
    if "slack_weight" in c and c.get("limit", c.get("preferred")) != c.get("preferred"):
        parts.append(f"w_s = {c['slack_weight']:g}")
    return ", ".join(p for p in parts if p)


# ---------------------------------------------------------------------------------------------
# Fixture geometry in a projection (i, j) of the base frame; points in mm


def unit(v):
    v = np.asarray(v, dtype=float)
    n = np.linalg.norm(v)
    return v / n if n > 0 else v


def curve_points(params, n=800):
    if "sinusoid" in params:
        s = params["sinusoid"]
        a = unit(s.get("axis", [1, 0, 0]))
        b = np.asarray(s.get("amplitude_axis", [0, 1, 0]), dtype=float)
        b = unit(b - a * a.dot(b))
        origin = np.asarray(s.get("origin", [0, 0, 0]), dtype=float)
        t = np.linspace(s["start"], s["end"], n)
        y = s["amplitude"] * np.sin(2 * math.pi * t / s["wavelength"] + s.get("phase", 0.0))
        return origin[:, None] + np.outer(a, t) + np.outer(b, y)
    if "polyline" in params:
        return np.asarray(params["polyline"]["points"], dtype=float).T
    return None


def finite_points(f):
    """The points of fixture f's bounded geometry (base frame, m), 3 x k, or None."""
    prim, params = f.get("primitive"), f.get("params", {})
    if prim == "follow_curve":
        return curve_points(params)
    key = {"stay_on_point": "point", "port": "port"}.get(prim)
    if key and key in params:
        return np.asarray(params[key], dtype=float).reshape(3, 1)
    return None


def draw_circles(ax, centre, f, i, j, color, label):
    c = f.get("constraint", {})
    ax.plot([centre[i] * MM], [centre[j] * MM], "+", color=color, ms=10, mew=1.5, label=label)
    if "preferred" not in c:
        return
    ax.add_patch(plt.Circle((centre[i] * MM, centre[j] * MM), c["preferred"] * MM, fill=False,
                            ls=":", color=color, lw=0.9))
    if c.get("limit", c["preferred"]) != c["preferred"]:
        ax.add_patch(plt.Circle((centre[i] * MM, centre[j] * MM), c["limit"] * MM, fill=False,
                                ls="--", color=color, lw=0.9))


def clip_line(p, d, lo, hi):
    """The segment of the 2-D line p + t d inside the box [lo, hi] (mm), or None."""
    t0, t1 = -np.inf, np.inf
    for k in range(2):
        if abs(d[k]) < 1e-12:
            if not lo[k] <= p[k] <= hi[k]:
                return None
            continue
        a, b = (lo[k] - p[k]) / d[k], (hi[k] - p[k]) / d[k]
        t0, t1 = max(t0, min(a, b)), min(t1, max(a, b))
    if t0 > t1:
        return None
    return [p[0] + t0 * d[0], p[0] + t1 * d[0]], [p[1] + t0 * d[1], p[1] + t1 * d[1]]


def draw_fixture(ax, f, i, j, lo, hi, color):
    """Draws fixture f's geometry in the (i, j) projection, within the box [lo, hi] (mm) for
    unbounded lines and planes; returns False if it has none there."""
    prim, params, name = f.get("primitive"), f.get("params", {}), f.get("name", "?")
    c = f.get("constraint", {})
    if prim == "follow_curve":
        pts = curve_points(params)
        if pts is None:
            return False
        ax.plot(pts[i] * MM, pts[j] * MM, color=color, lw=4, alpha=0.35,
                label=f"{name}: curve ({constraint_note(f)})", zorder=1)
        return True
    if prim in ("stay_on_point", "port"):
        pts = finite_points(f)
        if pts is None:
            return False
        p = pts[:, 0]
        where = ", ".join(f"{v * MM:g}" for v in p)
        draw_circles(ax, p, f, i, j, color,
                     f"{name}: {prim} at ({where}) mm ({constraint_note(f)})")
        return True
    if prim == "move_along_line" and "point" in params and "direction" in params:
        p, d = np.asarray(params["point"], dtype=float) * MM, unit(params["direction"])
        if abs(d[i]) + abs(d[j]) < 1e-9:  # along the viewing axis: a point
            ax.plot([p[i]], [p[j]], "x", color=color, label=f"{name}: line")
            return True
        seg = clip_line((p[i], p[j]), (d[i], d[j]), lo, hi)
        if seg is None:
            return False
        ax.plot(*seg, color=color, lw=3, alpha=0.35, label=f"{name}: line ({constraint_note(f)})",
                zorder=1)
        return True
    if prim == "stay_above_plane" and "point" in params and "normal" in params:
        p, n = np.asarray(params["point"], dtype=float) * MM, unit(params["normal"])
        k = 3 - i - j
        if abs(n[k]) > 1e-9:  # the plane is not seen edge-on in this projection
            return False
        drawn = False
        # Boundary at error r (the depth below the plane, m): n'(x - p) = -r.
        for r, ls, what in ((0.0, "-", "plane"), (c.get("preferred"), ":", "preferred"),
                            (c.get("limit"), "--", "limit")):
            if r is None or (what == "limit" and r == c.get("preferred")):
                continue
            base = (p[i] - r * MM * n[i], p[j] - r * MM * n[j])
            seg = clip_line(base, (-n[j], n[i]), lo, hi)
            if seg is None:
                continue
            ax.plot(*seg, ls, color=color, lw=2.0 if what == "plane" else 1.0,
                    label=f"{name}: {what}" + ("" if what == "plane" else
                                               f" (depth {r * MM:g} mm)"))
            drawn = True
        return drawn
    return False


def draw_trajectories(ax, run, i, j, legend=True):
    """Every task frame's path and every fixture's geometry, projected on axes (i, j)."""
    paths = {fr: run.frame_xyz(fr) for fr in run.frames}
    paths = {k: v for k, v in paths.items() if v is not None}
    # The view: the frames' paths and the fixtures' bounded geometry, with a margin.
    pts = [p for p in paths.values()] + [q for q in map(finite_points, run.fixtures)
                                         if q is not None]
    if pts:
        allp = np.hstack(pts)[[i, j]] * MM
        lo, hi = np.nanmin(allp, axis=1), np.nanmax(allp, axis=1)
    else:
        lo, hi = np.array([-10.0, -10.0]), np.array([10.0, 10.0])
    margin = max(0.1 * float(np.max(hi - lo)), 1.0)
    lo, hi = lo - margin, hi + margin
    fixture_colors = iter(["k", "C7", "C8", "C9", "C5", "C6"])
    not_drawn = []
    for f in run.fixtures:
        if f.get("primitive") == "follow_input":
            continue
        color = next(fixture_colors, "k")
        if not draw_fixture(ax, f, i, j, lo, hi, color):
            not_drawn.append(f.get("name", "?"))
    for k, (name, p) in enumerate(paths.items()):
        ax.plot(p[i] * MM, p[j] * MM, color=f"C{k % 5}", lw=1.2, label=f"frame {name}",
                zorder=3)
        ax.plot([p[i][0] * MM], [p[j][0] * MM], "o", color=f"C{k % 5}", ms=3, zorder=4)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_xlabel(f"{AXES[i]} (mm), base frame")
    ax.set_ylabel(f"{AXES[j]} (mm), base frame")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, lw=0.3)
    if legend:
        ax.legend(fontsize=6, loc="best")
    return not_drawn


# ---------------------------------------------------------------------------------------------
# The figures of one run (`vfkit plot`)


def fig_trajectories(run, out):
    fig, axes = plt.subplots(1, 3, figsize=(15, 5.6))
    missing = None
    handles = {}
    for ax, (i, j) in zip(axes, ((0, 1), (0, 2), (1, 2))):
        not_drawn = set(draw_trajectories(ax, run, i, j, legend=False))
        missing = not_drawn if missing is None else missing & not_drawn
        ax.set_title(f"{AXES[i]}-{AXES[j]} projection", fontsize=9)
        for h, label in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(label, h)
    note = "circles: dotted preferred, dashed limit radius; dots: start"
    if missing:
        names = [f.get("name", "?") for f in run.fixtures if f.get("name") in missing]
        note += f"; no position geometry drawn for: {', '.join(names)}"
    fig.suptitle(f"{run.title}: task frames (true kinematics)\n{note}", fontsize=9)
    fig.legend(list(handles.values()), list(handles.keys()), loc="lower center",
               ncol=min(4, max(1, len(handles))), fontsize=7, frameon=False)
    fig.tight_layout(rect=(0, 0.06 + 0.025 * ((len(handles) - 1) // 4), 1, 1))
    fig.savefig(out, dpi=100)
    plt.close(fig)


def fig_errors(run, out):
    fixtures = [s for s in run.constrained if f"{s['name']}_error" in run.cols]
    if not fixtures:
        return False
    fig, axes = plt.subplots(len(fixtures), 1, figsize=(9, 2.8 * len(fixtures) + 0.6),
                             squeeze=False, sharex=True)
    for ax, s in zip(axes[:, 0], fixtures):
        k, unit_name = scale_of(s["primitive"])
        name = s["name"]
        ax.plot(run.time, run.cols[f"{name}_error"] * k, color="C0", lw=1.1,
                label=f"{name} error (true kinematics)")
        lin = run.cols.get(f"{name}_error_linearised")
        if lin is not None:
            ax.plot(run.time, lin * k, color="C1", lw=0.8, alpha=0.7,
                    label="predicted after dq (linearised)")
        r = s.get("regions", {})
        lines = [("preferred", ":", "C2"), ("limit", "--", "C3"), ("enforced", "-.", "k")]
        for key, ls, color in lines:
            if key not in r:
                continue
            if key == "limit" and r["limit"] == r.get("preferred"):
                continue
            if key == "enforced" and abs(r["enforced"] - r.get("limit", math.nan)) < 1e-15:
                continue
            what = {"preferred": "preferred", "limit": "limit",
                    "enforced": f"enforced by the {s['form']} form"}[key]
            ax.axhline(r[key] * k, color=color, ls=ls, lw=0.9,
                       label=f"{what}: {r[key] * k:.4g} {unit_name}")
        soft = "soft" if s.get("soft") else "hard"
        form = s["form"] + (f", N = {s['hyperplanes']}" if s["form"] == "linear" else "")
        ax.set_title(f"{name} ({s['primitive']}, {form}, {soft}): max error "
                     f"{s.get('max_error', math.nan) * k:.4g} {unit_name}", fontsize=9)
        ax.set_ylabel(f"error ({unit_name})")
        ax.grid(True, lw=0.3)
        ax.legend(fontsize=7, loc="best")
    axes[-1, 0].set_xlabel("time (s)")
    fig.suptitle(run.title, fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return True


def positive(v):
    v = np.array(v, dtype=float)
    v[~(v > 0)] = np.nan  # log scale: zeros and failed cycles (nan) are not drawn
    return v


def fig_objective(run, out):
    fig, ax = plt.subplots(figsize=(9, 4.5))
    drawn = False
    if "objective" in run.cols and np.any(run.cols["objective"] > 0):
        ax.plot(run.time, positive(run.cols["objective"]), color="k", lw=1.4, label="objective")
        drawn = True
    for k, f in enumerate(run.fixtures):
        name = f.get("name", "?")
        for col, ls, what in ((f"{name}_objective", "-", "objective"),
                              (f"{name}_slack_cost", "--", "slack cost")):
            v = run.cols.get(col)
            if v is not None and np.any(v > 0):
                w = f.get("weight")
                weight = f", weight {w:g}" if what == "objective" and w is not None else ""
                ax.plot(run.time, positive(v), ls, color=f"C{k % 10}", lw=1.0,
                        label=f"{name} {what} ({f.get('primitive', '?')}{weight})")
                drawn = True
    if drawn:
        ax.set_yscale("log")
        top = ax.get_ylim()[1]
        ax.set_ylim(bottom=max(ax.get_ylim()[0], top * 1e-16))  # 16 decades below the largest
        ax.legend(fontsize=7, loc="best")
    else:
        ax.text(0.5, 0.5, "every objective term is zero", transform=ax.transAxes, ha="center")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("objective term (m^2 or rad^2)\nlog scale, zeros not drawn")
    ax.set_title(f"{run.title}: objective terms at the commanded dq", fontsize=9)
    ax.grid(True, lw=0.3, which="both")
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


def fig_solve_time(run, out):
    fig, ax = plt.subplots(figsize=(9, 4.5))
    t = run.cols["solve_time_us"]
    ax.plot(run.time, t, color="C0", lw=0.6, label="solve time")
    st = run.summary.get("solve_time_us", {})
    for key, ls in (("median", "--"), ("p99", ":")):
        if key in st:
            ax.axhline(st[key], color="C1", ls=ls, lw=1.0, label=f"{key} {st[key]:.3g} us")
    failed = [k for k, s in enumerate(run.status) if s != "ok"]
    if failed:
        ax.plot(run.time[failed], t[failed], "rx", ms=4, label=f"not ok ({len(failed)} cycles)")
    ax.set_yscale("log")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("solve time (us, wall clock)")
    if "iterations" in run.cols:
        ax2 = ax.twinx()
        ax2.plot(run.time, run.cols["iterations"], color="C2", lw=0.5, alpha=0.6)
        ax2.set_ylabel("solver iterations", color="C2")
    solver = run.summary.get("solver") or run.assembly.get("solver", {}).get("plugin", "?")
    ax.set_title(f"{run.title}: solver {solver}, {len(t)} cycles", fontsize=9)
    ax.grid(True, lw=0.3, which="both")
    ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


def plot_all(run_dir, out_dir):
    run = Run(run_dir)
    out = pathlib.Path(out_dir) if out_dir else run.dir
    out.mkdir(parents=True, exist_ok=True)
    written = [out / "trajectories.png"]
    fig_trajectories(run, written[-1])
    if fig_errors(run, out / "errors.png"):
        written.append(out / "errors.png")
    written.append(out / "objective.png")
    fig_objective(run, written[-1])
    written.append(out / "solve_time.png")
    fig_solve_time(run, written[-1])
    return written


# ---------------------------------------------------------------------------------------------
# The paper's figures, several runs side by side


def fig8_trajectories(run_dirs, out):
    runs = [Run(d) for d in run_dirs]
    fig, axes = plt.subplots(1, len(runs), figsize=(5.2 * len(runs), 4.8), squeeze=False)
    for ax, run in zip(axes[0], runs):
        draw_trajectories(ax, run, 0, 1)
        notes = [f"{f['name']}: {constraint_note(f)}" for f in run.fixtures
                 if "constraint" in f]
        ax.set_title(f"{run.title}\n" + "; ".join(notes) + "\nprojected on the x-y plane",
                     fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def force_norm(run):
    return np.sqrt(run.cols["force_x"] ** 2 + run.cols["force_y"] ** 2 + run.cols["force_z"] ** 2)


def fig67_normal_force(run_dirs, out_objective, out_error):
    runs = [Run(d) for d in run_dirs]
    for out, what in ((out_objective, "objective"), (out_error, "error")):
        fig, axes = plt.subplots(1, len(runs), figsize=(5.2 * len(runs), 4.0), squeeze=False)
        for ax, run in zip(axes[0], runs):
            force = force_norm(run)
            notes = "; ".join(f"{f['name']}: {constraint_note(f)}" for f in run.fixtures
                              if "constraint" in f)
            if what == "objective":
                inputs = [f for f in run.fixtures if f.get("primitive") == "follow_input"]
                cols = [(f"{f['name']}_objective", f["name"]) for f in inputs] or \
                       [("objective", "objective")]
                for k, (col, name) in enumerate(cols):
                    # m^2 -> um^2
                    ax.plot(force, run.cols[col] * 1e12, color=f"C{k}", label=f"{name} objective")
                ax.set_ylabel("objective ||J dq - dx_d||^2 (um^2)")
                ax.legend(fontsize=7)
                note = ""
            else:
                for k, s in enumerate(run.constrained):
                    col = f"{s['name']}_error"
                    if col not in run.cols:
                        continue
                    scale, unit_name = scale_of(s["primitive"])
                    color = ["C0", "C3", "C2", "C4"][k % 4]
                    ax.plot(force, run.cols[col] * scale, color=color,
                            label=f"{s['name']} error ({s['primitive']})")
                    r = s["regions"]
                    ax.axhline(r["preferred"] * scale, color=color, ls=":", lw=0.8)
                    ax.axhline(r["limit"] * scale, color=color, ls="--", lw=0.8)
                    if r["enforced"] != r["limit"]:
                        ax.axhline(r["enforced"] * scale, color=color, ls="-.", lw=0.8)
                ax.set_ylabel("error on the true kinematics (mm)")
                ax.legend(fontsize=7)
                note = "\ndotted: preferred, dashed: limit, dash-dot: enforced by the form"
            ax.set_xlabel("magnitude of the user's force (N)")
            ax.grid(True, lw=0.3)
            ax.set_title(f"{run.title}\n{notes}{note}", fontsize=8)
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


def fig5_planar(run_dirs, out):
    fig, (ax_arm, ax_frame) = plt.subplots(1, 2, figsize=(10.5, 4.6))
    drawn_regions = set()
    held = []
    for k, run_dir in enumerate(run_dirs):
        run = Run(run_dir)
        color = f"C{k}"
        point_fixtures = [f for f in run.fixtures if f.get("primitive") == "stay_on_point"]
        if not point_fixtures:
            raise NotARun(f"{run.dir}: planar needs a stay_on_point fixture")
        fx = point_fixtures[0]
        c = fx["constraint"]
        form = c.get("form", "?")
        links = run.assembly.get("robot", {}).get("params", {}).get("links")
        qs = [name for name in run.cols if name.startswith("q_")]
        n = len(run.time)
        if links:
            for i in range(0, n, max(1, n // 6)):
                xs, ys = planar_arm([run.cols[q][i] for q in qs], links)
                ax_arm.plot(xs, ys, "-o", color=color, ms=2, lw=0.8, alpha=0.35 + 0.65 * i / n)
        for frame in run.frames:
            p = run.frame_xyz(frame)
            if p is not None and frame != fx["frame"]:
                ax_arm.plot(p[0], p[1], color=color, lw=1.2, label=f"{frame}, {form}")
        p = run.frame_xyz(fx["frame"])
        ax_frame.plot(p[0] * MM, p[1] * MM, color=color, lw=1.2, label=f"{fx['frame']}, {form}")
        held.append(fx["frame"])
        centre, r = fx["params"]["point"], c["preferred"]
        if "circle" not in drawn_regions:
            drawn_regions.add("circle")
            ax_frame.add_patch(plt.Circle((centre[0] * MM, centre[1] * MM), r * MM, fill=False,
                                          color="k", lw=0.8,
                                          label=f"{fx['name']}: preferred ({r * MM:g} mm)"))
        # A linear form of 6 hyperplanes is a cube; its section in the arm's plane a square.
        if form == "linear" and c.get("hyperplanes") == 6 and "cube" not in drawn_regions:
            drawn_regions.add("cube")
            ax_frame.add_patch(plt.Rectangle(((centre[0] - r) * MM, (centre[1] - r) * MM),
                                             2 * r * MM, 2 * r * MM, fill=False, color=color,
                                             ls="--", lw=0.8,
                                             label="linear form, 6 hyperplanes (cube section)"))
    ax_arm.set_aspect("equal", adjustable="datalim")
    ax_arm.set_xlabel("x (m)")
    ax_arm.set_ylabel("y (m)")
    robot = run.assembly.get("robot", {}).get("plugin", "robot")
    ax_arm.set_title(f"(a) the arm ({robot}), {' / '.join(sorted(set(held)))} held to a point",
                     fontsize=9)
    ax_arm.grid(True, lw=0.3)
    ax_arm.legend(fontsize=7)
    ax_frame.set_aspect("equal", adjustable="datalim")
    ax_frame.set_xlabel("x (mm)")
    ax_frame.set_ylabel("y (mm)")
    ax_frame.set_title(f"(b) {' / '.join(sorted(set(held)))}: linear against nonlinear form",
                       fontsize=9)
    ax_frame.grid(True, lw=0.3)
    ax_frame.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


# ---------------------------------------------------------------------------------------------

FIGURES = ("trajectories", "normal_force", "planar")


def main(argv):
    if argv and argv[0] in FIGURES:
        p = argparse.ArgumentParser(prog="plot_run.py", description=__doc__,
                                    formatter_class=argparse.RawTextHelpFormatter)
        p.add_argument("figure", choices=FIGURES)
        p.add_argument("runs", nargs="+", help="run folders (vfkit run --out)")
        p.add_argument("-o", "--out", required=True, help="PNG to write")
        p.add_argument("-e", "--error-out", help="normal_force: PNG of the error (Figure 7)")
        a = p.parse_args(argv)
        if a.figure == "trajectories":
            fig8_trajectories(a.runs, a.out)
        elif a.figure == "normal_force":
            fig67_normal_force(a.runs, a.out, a.error_out or a.out.replace(".png", "_error.png"))
        else:
            fig5_planar(a.runs, a.out)
        print(a.out)
        return 0
    p = argparse.ArgumentParser(prog="plot_run.py", description=__doc__,
                                formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("run", help="run folder (vfkit run --out)")
    p.add_argument("--out", help="folder for the PNG files (default: the run folder)")
    a = p.parse_args(argv)
    for f in plot_all(a.run, a.out):
        print(f)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except NotARun as e:
        print(f"plot_run.py: {e}", file=sys.stderr)
        sys.exit(2)
