"""Tests of the vfkit Python module against the C++ command line on the same inputs.

Run by ctest (label "python") with PYTHONPATH=<build>/python, VFKIT_EXECUTABLE and
VFKIT_PLUGIN_PATH set.
"""
import json
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

import vfkit

HERE = pathlib.Path(__file__).resolve().parent
ARM = HERE / "arm.json"
VFKIT = os.environ.get("VFKIT_EXECUTABLE", "vfkit")


def cli_step(path, q=None, wrench=None):
    args = [VFKIT, "step", str(path)]
    if q is not None:
        args += ["--q", ",".join(repr(float(v)) for v in q)]
    if wrench is not None:
        args += ["--input", ",".join(repr(float(v)) for v in wrench)]
    done = subprocess.run(args, capture_output=True, text=True)
    assert done.returncode in (0, 1), done.stderr
    return json.loads(done.stdout)


def cli_error(args):
    done = subprocess.run([VFKIT] + args, capture_output=True, text=True)
    assert done.returncode == 2, (done.stdout, done.stderr)
    return done.stderr.strip()


def assert_close(a, b, tol=1e-12):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape
    assert np.max(np.abs(a - b), initial=0.0) <= tol, (a, b)


@pytest.mark.parametrize("wrench", [[0, 0, 0, 0, 0, 0], [2.0, -1.0, 0, 0, 0, 0],
                                    [30.0, 10.0, 0, 0, 0, 0]])
def test_step_matches_the_command_line(wrench):
    q = [0.25, -0.35, 0.3]
    cli = cli_step(ARM, q, wrench)
    py = vfkit.Controller(str(ARM)).step(np.array(q), np.array(wrench, float))
    assert py["status"] == cli["status"]
    assert py["reason"] == cli["reason"]
    assert_close(py["dq"], cli["dq"])
    assert_close(py["slack"], cli["slack"])
    assert py["objective"] == pytest.approx(cli["objective"], abs=1e-15, rel=1e-12)
    assert py["problem"] == cli["problem"]
    assert py["solver"]["status"] == cli["solver"]["status"]
    assert py["solver"]["iterations"] == cli["solver"]["iterations"]
    assert [f["name"] for f in py["fixtures"]] == [f["name"] for f in cli["fixtures"]]
    for a, b in zip(py["fixtures"], cli["fixtures"]):
        for key in ("nominal_error", "error_after", "constraint", "slack", "objective"):
            assert a[key] == pytest.approx(b[key], abs=1e-13), key


def test_pushing_past_the_preferred_region_uses_the_slack_of_the_soft_ball():
    # Independent of the CLI: inside the preferred radius (2 mm) no slack is used; pushed
    # past it the slack grows, and the hard limit (4 mm) holds after every dq up to the
    # linear form's circumscription (16 faces around the ball: "constraint" is measured on the
    # exact ball, error_after - limit).
    trace = vfkit.Controller(str(ARM)).run(100, np.array([3.0, -2.0, 0, 0, 0, 0]))
    ball = trace["fixtures"].index("ball")
    inside = trace["nominal_error"][:, ball] < 0.0015
    assert inside[0] and not inside[-1]
    assert np.all(trace["slack"][inside, ball] == 0.0)
    assert trace["slack"][-1, ball] > 0.0
    assert np.all(trace["constraint"][:, ball] <= 0.25 * 0.004)
    assert_close(trace["constraint"][:, ball], trace["error_after"][:, ball] - 0.004, 1e-15)
    assert isinstance(trace["dq"], np.ndarray) and trace["dq"].dtype == np.float64


def test_dict_and_file_give_the_same_controller():
    doc = json.loads(ARM.read_text())
    a = vfkit.Controller(str(ARM)).step(wrench=np.array([1.0, 2.0, 0, 0, 0, 0]))
    b = vfkit.Controller(doc).step(wrench=np.array([1.0, 2.0, 0, 0, 0, 0]))
    assert_close(a["dq"], b["dq"], 0.0)


def test_assembly_and_plugin_inspection():
    a = vfkit.load_assembly(str(ARM))
    assert a.name == "python test arm"
    assert a.robot == "planar_nlink" and a.solver == "qp"
    assert [f["primitive"] for f in a.fixtures] == ["stay_on_point", "follow_input"]
    used = a.plugins()
    assert [p["role"] for p in used] == ["robot", "fixture ball", "fixture handle", "solver"]
    robot = used[0]
    assert robot["kind"] == "robot" and robot["abi_version"] == vfkit.ABI_VERSION
    assert "links" in [p["name"] for p in robot["parameters"]]
    assert robot["given"]["links"] == [0.3, 0.2, 0.1]

    # The registry lists what `vfkit plugins --json` lists.
    cli = json.loads(subprocess.run([VFKIT, "plugins", "--json"], capture_output=True,
                                    text=True, check=True).stdout)["plugins"]
    py = vfkit.PluginRegistry().plugins()
    key = lambda p: (p["kind"], p["name"])
    assert sorted(map(key, py)) == sorted(map(key, cli))
    by_name = {key(p): p for p in cli}
    for p in py:
        assert p["parameters"] == by_name[key(p)]["parameters"]
    assert vfkit.PluginRegistry().find("solver", "qp")["kind"] == "solver"


def test_errors_are_input_errors_with_the_command_lines_message(tmp_path):
    doc = json.loads(ARM.read_text())
    doc["fixtures"][0]["constraint"]["limit"] = "far"
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    with pytest.raises(vfkit.InputError) as caught:
        vfkit.load_assembly(str(bad))
    assert issubclass(vfkit.InputError, ValueError)
    message = str(caught.value)
    assert "fixtures[0].constraint.limit" in message
    assert cli_error(["validate", str(bad)]).endswith(message)

    # A plugin parameter: checked when the controller is built.
    doc = json.loads(ARM.read_text())
    doc["robot"]["params"]["links"] = [0.3, -0.2]
    bad.write_text(json.dumps(doc))
    with pytest.raises(vfkit.InputError) as caught:
        vfkit.Controller(str(bad))
    assert "robot.params.links" in str(caught.value)
    assert cli_error(["step", str(bad)]).endswith(str(caught.value))

    c = vfkit.Controller(str(ARM))
    with pytest.raises(ValueError, match="q: expected 3 values, got 2"):
        c.step(np.zeros(2))
    with pytest.raises(vfkit.InputError, match="wrench: expected 6 values"):
        c.step(wrench=np.zeros(3))


def test_run_is_the_closed_loop_of_steps():
    wrench = np.array([3.0, -2.0, 0, 0, 0, 0])
    c = vfkit.Controller(str(ARM))
    n = 100
    trace = c.run(n, wrench)
    assert trace["q"].shape == (n + 1, 3) and trace["dq"].shape == (n, 3)
    assert trace["nominal_error"].shape == (n, 2)
    assert trace["frame_position"].shape == (n, 1, 3)
    assert trace["ok"].all() and trace["status"] == ["ok"] * n
    assert_close(trace["q"][1:], trace["q"][:-1] + trace["dq"], 0.0)
    assert_close(trace["t"], np.arange(n) * 1e-3, 1e-15)

    # The same loop by hand with a fresh controller, and the command line at one of its states.
    hand = vfkit.Controller(str(ARM))
    q = hand.initial_configuration
    for k in range(n):
        out = hand.step(q, wrench)
        assert_close(out["dq"], trace["dq"][k], 1e-15)
        q = q + out["dq"]
    k = 20
    cli = cli_step(ARM, trace["q"][k], wrench)
    assert_close(cli["dq"], trace["dq"][k], 1e-9)  # the CLI solves cold; the loop warm-starts

    # Free, the tip would move 0.05 (m/s)/N * |F| * 1 ms per cycle, 18 mm in 100 cycles; the
    # hard limit of 4 mm (linearised, 16 faces) holds it within the ball, pressed to the edge.
    free = 0.05 * np.linalg.norm(wrench[:3]) * 1e-3 * n
    assert free > 0.017
    tip = trace["frame_position"][:, 0, :]
    assert_close(np.linalg.norm(tip - [0.585, 0.079, 0.0], axis=1), trace["nominal_error"][:, 0],
                 1e-12)
    assert trace["nominal_error"][:, 0].max() <= 1.5 * 0.004
    assert trace["nominal_error"][-1, 0] > 0.002
    with pytest.raises(vfkit.InputError, match="cycles: expected >= 1"):
        c.run(0)


def test_benchmark_solves_the_controllers_problem():
    c = vfkit.Controller(str(ARM))
    result = c.benchmark(["qp"], solves=50, wrench=np.array([30.0, 10.0, 0, 0, 0, 0]))
    qp = result["qp"]
    assert qp["status"] == "optimal"
    assert qp["times_us"].shape == (50,)
    assert 0 < qp["min_us"] <= qp["median_us"] <= qp["p99_us"] <= qp["max_us"]
    assert qp["max_diff_from_controller"] < 1e-9
    with pytest.raises(vfkit.InputError, match="no_such_solver"):
        c.benchmark(["no_such_solver"], solves=1)


def test_run_scenario_matches_vfkit_run(tmp_path):
    doc = json.loads(ARM.read_text())
    doc["scenario"] = {"duration": 0.05,
                       "force": {"profile": "ramp", "from": [0, 0, 0, 0, 0, 0],
                                 "to": [3.0, -2.0, 0, 0, 0, 0], "start": 0.0, "end": 0.03}}
    path = tmp_path / "arm_run.json"
    path.write_text(json.dumps(doc))
    py = vfkit.run_scenario(str(path))
    out = tmp_path / "run"
    done = subprocess.run([VFKIT, "run", str(path), "--out", str(out), "--quiet"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert py["summary"]["cycles"] == summary["cycles"] == 50
    assert py["summary"]["hard_violations"] == summary["hard_violations"]
    lines = (out / "trace.csv").read_text().splitlines()
    header = lines[0].split(",")
    rows = [line.split(",") for line in lines[1:]]
    assert len(rows) == 50 == len(py["status"])
    for name in ("time", "q_joint1", "q_joint2", "q_joint3", "objective"):
        cli = np.array([float(r[header.index(name)]) for r in rows])
        assert_close(py["trace"][name], cli, 1e-12 * max(1.0, np.abs(cli).max()))
    assert py["status"] == [r[header.index("status")] for r in rows]
    assert py["q"].shape == (3,)
    with pytest.raises(vfkit.InputError, match="scenario"):
        vfkit.run_scenario(str(ARM))  # no scenario entry


def test_import_without_numpy_names_the_interpreter():
    # numpy made unimportable in a fresh interpreter: `import vfkit` itself must fail, clearly.
    code = "import sys; sys.modules['numpy'] = None; import vfkit"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=dict(os.environ))
    assert done.returncode != 0
    assert "ImportError: vfkit needs numpy" in done.stderr, done.stderr
    assert sys.executable in done.stderr, done.stderr
