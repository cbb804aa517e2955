#!/usr/bin/env python3
"""Writes the experiment assemblies of configs/ (the paper's Section IV-V scenarios).

The port-and-path variants differ only in the constraint form and the slack weight, so they
are generated from one description here to keep them in step. Run from anywhere:
    python3 tools/make_configs.py
"""
import json
import math
import pathlib

ROOT = pathlib.Path(__file__).resolve().parent.parent
CONFIGS = ROOT / "configs"

# The paper's geometry (Section IV): sinusoid of 20 mm amplitude and 15 mm wavelength, the
# port 30 mm above its centre. The tip starts at the curve's first end, x = -7.5 mm.
AMPLITUDE, WAVELENGTH = 0.02, 0.015
START, END = -0.0075, 0.0075
PORT = [0.0, 0.0, 0.03]
# Regions (m): preferred radius and forbidden boundary of the tip (path) and shaft (port).
PATH_REGIONS = (0.00025, 0.002)
PORT_REGIONS = (0.00025, 0.0015)
HYPERPLANES = 16
W_SOFT, W_HARD = 1e-3, 1e3


def steady_hand_q0(p_tip):
    """Joint values that put the tip at p_tip with the shaft through the port (RCM at
    (0, 0, 0.05) + stages, tool holder 0.05 above it, tool 0.1 long, q6 = q7 = 0)."""
    d = [p_tip[i] - PORT[i] for i in range(3)]
    n = math.sqrt(sum(v * v for v in d))
    d = [v / n for v in d]  # shaft direction, down towards the tip
    # R e_z = (sin q5, sin q4 cos q5, -cos q4 cos q5)
    q5 = math.asin(d[0])
    q4 = math.atan2(d[1], -d[2])
    stage = [p_tip[i] - (0.05 if i == 2 else 0.0) - 0.05 * d[i] for i in range(3)]
    return [round(v, 12) for v in stage + [q4, q5, 0.0, 0.0]]


def port_and_path(form, w_s, scenario, name, description, band=None):
    constraint = {"form": form}
    if form == "linear":
        constraint["hyperplanes"] = HYPERPLANES
    path = dict(constraint, preferred=PATH_REGIONS[0], limit=PATH_REGIONS[1], slack_weight=w_s)
    port = dict(constraint, preferred=PORT_REGIONS[0], limit=PORT_REGIONS[1], slack_weight=w_s)
    if band:
        path["band"] = port["band"] = band
    return {
        "name": name,
        "description": description,
        "robot": {
            "plugin": "steady_hand",
            # RCM tilts to +-45 deg: the curve's crests need ~34 deg about x through the port.
            "params": {
                "joint_lower": [-0.05, -0.05, -0.05, -0.7854, -0.7854, -3.14159265, -0.025],
                "joint_upper": [0.05, 0.05, 0.05, 0.7854, 0.7854, 3.14159265, 0.025],
            },
            "q0": steady_hand_q0([START, 0.0, 0.0]),
        },
        "frames": [
            {"name": "tip", "link": "tool_tip"},
            {"name": "handle", "link": "handle"},
            {"name": "shaft", "type": "closest_point", "link": "tool_holder", "target": PORT},
        ],
        "fixtures": [
            {"name": "path", "primitive": "follow_curve", "frame": "tip", "weight": 0.0,
             "params": {"sinusoid": {"amplitude": AMPLITUDE, "wavelength": WAVELENGTH,
                                     "start": START, "end": END}},
             "constraint": path},
            {"name": "port", "primitive": "port", "frame": "shaft", "weight": 0.0,
             "params": {"port": PORT},
             "constraint": port},
            {"name": "hand", "primitive": "follow_input", "frame": "handle", "weight": 1.0,
             "params": {"rotation": False}},
        ],
        "solver": {"plugin": "qp" if form == "linear" else "sqp"},
        "input": {"frame": "handle", "force_gain": 0.01},
        "bounds": {"max_joint_step": [0.001]},
        "period": 0.001,
        "scenario": scenario,
    }


# Table III's experiment: the user carries the tip from one end of the curve to the other.
# Through the port the tip moves opposite to the handle (handle axes: x = base x, y = -base y),
# so the user pushes the handle against each quarter-wave chord of the curve in turn: a 4 N
# force, constant along each chord, turned in 0.1 s when the tip has reached the trough (2.2 s)
# and the crest (6.4 s). (A force constant along the curve's axis alone barely moves the tip
# on the steep flanks, slope 8.4: it pushes almost normal to the path there.)
F = 4.0
DOWN = [round(-0.184 * F, 6), round(-0.983 * F, 6), 0.0, 0.0, 0.0, 0.0]
UP = [round(-0.184 * F, 6), round(0.983 * F, 6), 0.0, 0.0, 0.0, 0.0]
TRAVERSE = {
    "description": "traverse the path from one end to the other: 4 N on the handle along each "
                   "quarter-wave chord in turn",
    "duration": 8.3,
    # One cycle's linearisation error: when the user pushes into a wall the joint-step bound
    # (1e-3 per cycle) becomes active and the true kinematics differ from the linearised
    # ones by up to ~5 um (half the robot's 10 um resolution) at the next cycle.
    "tolerance": 5e-6,
    "force": {"profile": "piecewise", "points": [
        {"time": t, "wrench": w} for t, w in
        ((0.0, DOWN), (2.2, DOWN), (2.3, UP), (6.4, UP), (6.5, DOWN), (8.3, DOWN))]},
}
# Figures 6 and 7: a force growing from 0 to 2 N normal to the path at the start point.
slope = AMPLITUDE * 2 * math.pi / WAVELENGTH * math.cos(2 * math.pi * START / WAVELENGTH)
# Unit normal in the base xy plane, perpendicular to the tangent (1, slope), towards +x.
normal_base = [abs(slope) / math.hypot(1, slope), -math.copysign(1.0, slope) / math.hypot(1, slope), 0.0]
normal_handle = [normal_base[0], -normal_base[1], 0.0]  # handle axes: y and z flipped
STIFFNESS = 5000.0  # N/m: the band's edge (1.75 mm) at 8.75 N on the tip, past the 2 N ramp
RAMP = {
    "description": "a gradually increasing force normal to the path: 0 to 2 N in 2 s",
    "duration": 2.0,
    "tolerance": 1e-6,
    "force": {"profile": "ramp", "from": [0.0] * 6,
              "to": [round(2.0 * v, 9) for v in normal_handle] + [0.0, 0.0, 0.0],
              "start": 0.0, "end": 2.0},
}


def write(name, doc):
    path = CONFIGS / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc, indent=2) + "\n")


def main():
    # The demo's default: soft, linear form (the nonlinear form needs the `sqp` solver, which
    # is not on main yet).
    write("port_and_path.json",
          port_and_path("linear", W_SOFT, TRAVERSE, "port and path (demo: soft, linear)",
                        "Section IV: tip on the sinusoid, shaft through the port, soft "
                        "(w_s = 1e-3), linear form (16 hyperplanes); " + TRAVERSE["description"]))
    # The paper's experiments in its own formulation: in the linear form a slack per
    # hyperplane (`band: per_face`; the demo above keeps the default radial band).
    for form in ("linear", "nonlinear"):
        band = "per_face" if form == "linear" else None
        how = f"{form} form" + (" with the paper's slack per hyperplane" if band else "")
        for kind, w_s in (("soft", W_SOFT), ("hard", W_HARD)):
            write(f"port_and_path_{kind}_{form}.json",
                  port_and_path(form, w_s, TRAVERSE, f"port and path, {kind}, {form}",
                                f"Section IV: tip on the sinusoid, shaft through the port, "
                                f"{kind} (w_s = {w_s:g}), {how}; " + TRAVERSE["description"],
                                band))
            write(f"port_and_path_normal_force_{kind}_{form}.json",
                  port_and_path(form, w_s, RAMP, f"port and path, normal force, {kind}, {form}",
                                f"Figures 6 and 7: {kind} (w_s = {w_s:g}), {how}; " +
                                RAMP["description"], band))
    # Figures 6 and 7 with a physical stiffness instead of the paper's raw slack weight: the
    # band resists in proportion to the penetration (docs/fixture-format.md, "Stiffness"), in
    # the nonlinear form and in the linear form with its default radial band slack.
    for form in ("linear", "nonlinear"):
        doc = port_and_path(form, W_SOFT, RAMP,
                            f"port and path, normal force, stiffness 5000 N/m, {form}",
                            "Figures 6 and 7 with constraint.stiffness 5000 N/m on the path and "
                            f"the port, {form} form; " + RAMP["description"])
        for fixture in doc["fixtures"]:
            constraint = fixture.get("constraint")
            if constraint and "slack_weight" in constraint:
                del constraint["slack_weight"]
                constraint["stiffness"] = STIFFNESS
        write(f"port_and_path_normal_force_stiffness_{form}.json", doc)


# Figure 5: a planar 6-link arm whose joint 3 is held within 5 mm of where it starts while a
# constant force on the tip drags the arm; the same motion in both constraint forms.
PLANAR_LINKS = [0.3, 0.25, 0.2, 0.15, 0.1, 0.05]
PLANAR_Q0 = [0.4, 0.4, 0.4, 0.4, 0.4, 0.4]


def planar_point(q, links, upto):
    x = y = th = 0.0
    for i in range(upto):
        th += q[i]
        x += links[i] * math.cos(th)
        y += links[i] * math.sin(th)
    return [round(x, 12), round(y, 12), 0.0]


def planar(form):
    constraint = {"form": form, "preferred": 0.005}
    if form == "linear":
        constraint["hyperplanes"] = 6  # a cube about the ball: a square in the arm's plane
        # The paper's construction (Figure 3): the cube circumscribes the ball, so its corners
        # reach sqrt(2) x the radius in the arm's plane, the overshoot Figure 5 shows.
        constraint["polytope"] = "circumscribed"
    return {
        "name": f"planar 6-link, joint 3 held to a point, {form}",
        "description": "Figure 5: joint 3 held within 5 mm of a point while the user drags the "
                       f"tip; {form} form",
        "robot": {"plugin": "planar_nlink", "params": {"links": PLANAR_LINKS}, "q0": PLANAR_Q0},
        "frames": [{"name": "joint3", "link": "link3"}, {"name": "tip", "link": "tip"}],
        "fixtures": [
            {"name": "joint3_on_point", "primitive": "stay_on_point", "frame": "joint3",
             "weight": 0.0, "params": {"point": planar_point(PLANAR_Q0, PLANAR_LINKS, 2)},
             "constraint": constraint},
            {"name": "hand", "primitive": "follow_input", "frame": "tip", "weight": 1.0,
             "params": {"rotation": False}},
        ],
        "solver": {"plugin": "qp" if form == "linear" else "sqp"},
        "input": {"frame": "", "force_gain": 0.05},
        "bounds": {"max_joint_step": [0.01]},
        "period": 0.001,
        "scenario": {
            "description": "a constant 2 N on the tip towards -x, then +y",
            "duration": 3.0,
            "force": {"profile": "piecewise", "points": [
                {"time": 0.0, "wrench": [-2.0, 0, 0, 0, 0, 0]},
                {"time": 1.5, "wrench": [-2.0, 0, 0, 0, 0, 0]},
                {"time": 1.6, "wrench": [0, 2.0, 0, 0, 0, 0]}]},
        },
    }


def example(primitive, params, constraint, wrench, description, frame="tip", extra_frames=()):
    fixtures = [{"name": primitive, "primitive": primitive, "frame": frame, "weight": 0.0,
                 "params": params}]
    if constraint:
        fixtures[0]["constraint"] = constraint
    if primitive != "follow_input":
        fixtures.append({"name": "hand", "primitive": "follow_input", "frame": "handle",
                         "weight": 1.0, "params": {"rotation": False}})
    else:
        fixtures[0]["weight"] = 1.0
    return {
        "name": f"{primitive} example",
        "description": description,
        "robot": {"plugin": "steady_hand"},
        "frames": [{"name": "tip", "link": "tool_tip"}, {"name": "handle", "link": "handle"}]
        + list(extra_frames),
        "fixtures": fixtures,
        "solver": {"plugin": "qp"},
        "input": {"frame": "handle", "force_gain": 0.01},
        "bounds": {"max_joint_step": [0.001]},
        "scenario": {"description": description, "duration": 1.0,
                     "force": {"profile": "constant", "wrench": wrench}},
    }


def soft_linear(preferred, limit, n=16):
    return {"form": "linear", "hyperplanes": n, "preferred": preferred, "limit": limit,
            "slack_weight": 1e-3}


EXAMPLES = {
    "stay_on_point": example(
        "stay_on_point", {"point": [0, 0, 0]}, soft_linear(0.0005, 0.001, 20), [1, 1, 0, 0, 0, 0],
        "the tip stays within 1 mm of the origin while the user pushes the handle sideways"),
    "maintain_direction": example(
        "maintain_direction", {"direction": [0, 0, -1]},
        {"form": "linear", "hyperplanes": 20, "preferred": 0.05}, [1, 0, 0, 0, 0, 0],
        "the tool keeps pointing down (within 0.05 rad) while the user pushes the handle along x"),
    "move_along_line": example(
        "move_along_line", {"point": [0, 0, 0], "direction": [1, 0, 0]},
        soft_linear(0.0005, 0.002, 8), [1, 1, 0, 0, 0, 0],
        "the tip moves along the base x axis only; the push along y is resisted"),
    "rotate_around_line": example(
        "rotate_around_line", {"direction": [1, 0, 0]},
        {"form": "linear", "hyperplanes": 16, "preferred": 0.01}, [1, 0, 0, 0, 0, 0],
        "the tool stays perpendicular to the base x axis (within 0.01 rad) as the user pushes "
        "the handle along x"),
    "stay_above_plane": example(
        "stay_above_plane", {"point": [0, 0, -0.002], "normal": [0, 0, 1]},
        {"form": "linear", "preferred": -0.001, "limit": 0.0, "slack_weight": 1e-3},
        [0, 0, 1, 0, 0, 0],
        "the user pushes the tip down onto a floor 2 mm below it; it stops at the floor"),
    "follow_curve": example(
        "follow_curve", {"sinusoid": {"amplitude": 0.005, "wavelength": 0.04,
                                      "start": -0.02, "end": 0.02}},
        soft_linear(0.0002, 0.001), [-1, 0, 0, 0, 0, 0],
        "the tip follows a gentle sinusoid as the user pushes the handle along x"),
    "port": example(
        "port", {"port": [0, 0, 0.03]}, soft_linear(0.0005, 0.001), [1, 0.5, 0, 0, 0, 0],
        "the shaft pivots through a port 30 mm above the tip as the user moves the handle",
        frame="shaft",
        extra_frames=[{"name": "shaft", "type": "closest_point", "link": "tool_holder",
                       "target": [0, 0, 0.03]}]),
    "follow_input": example(
        "follow_input", {"rotation": False}, None, [1, 0, 0, 0, 0, 0],
        "no fixture: the handle moves with the user's force (admittance), 10 mm/s per N",
        frame="handle"),
}


def write_more():
    for form in ("linear", "nonlinear"):
        write(f"planar_6link_point_{form}.json", planar(form))
    for name, doc in EXAMPLES.items():
        write(f"examples/{name}.json", doc)


if __name__ == "__main__":
    main()
    write_more()
