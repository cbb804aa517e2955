"""The standard-library Python client against the vfkit program (ctest label `serve`):
a synchronised run of cycles, a corrupt datagram and a jump held, the example script.

usage: serve_python_test.py VFKIT SOURCE_DIR
"""

import os
import subprocess
import sys

vfkit, source = sys.argv[1], sys.argv[2]
sys.path.insert(0, os.path.join(source, "tools", "client", "python"))
import vfkit_client  # noqa: E402

fixture = os.path.join(source, "configs", "port_and_path.json")
serve = subprocess.Popen([vfkit, "serve", fixture, "--bind", "127.0.0.1:0", "--late-factor", "1e6",
                          "--timeout-periods", "5000", "--duration", "60"],
                         stdout=subprocess.PIPE, text=True)
try:
    line = serve.stdout.readline()
    port = int(line.split("listening on 127.0.0.1:")[1].split()[0])
    client = vfkit_client.Client(("127.0.0.1", port), timeout=2.0)
    import json
    q = json.load(open(fixture))["robot"]["q0"]
    for k in range(300):
        command = client.cycle(q, (0, 1.0, 0, 0, 0, 0))
        assert command is not None, f"cycle {k}: no answer"
        assert command.link == "ok" and command.cycle_status == "ok", (k, command)
        assert command.sequence == k + 1
        assert len(command.fixtures) == 3 and len(command.dq) == 7
        q = command.q_next
    assert any(abs(v) > 0 for v in command.dq), "the user's push moved the robot"

    bad = bytearray(vfkit_client.encode_state(client.sequence, 0, q, (0,) * 6))
    bad[45] ^= 1
    client.send(bytes(bad))
    held = client.receive()
    assert held.link == "corrupt" and held.dq == [0.0] * 7, held

    jumped = list(q)
    jumped[3] += 0.05
    held = client.cycle(jumped)
    assert held.link == "q_jump" and held.q_next == jumped, held

    out = subprocess.run([sys.executable, os.path.join(source, "tools", "client", "python", "example.py"),
                          fixture, f"127.0.0.1:{port}"], capture_output=True, text=True, timeout=60)
    # The example is a second robot on the same server: its sync takes the link over.
    assert out.returncode == 0 and "cycle 0: ok" in out.stdout, out.stdout + out.stderr
    # The port-and-path scenario through the wire from Python, against vfkit run's trace.
    import tempfile
    with tempfile.TemporaryDirectory() as run:
        subprocess.run([vfkit, "run", fixture, "--duration", "1", "--out", run, "--force",
                        "--quiet"], check=True, timeout=120)
        out = subprocess.run([sys.executable, os.path.join(source, "tools", "serve_scenario.py"),
                              fixture, "--server", f"127.0.0.1:{port}", "--duration", "1",
                              "--compare", os.path.join(run, "trace.csv")],
                             capture_output=True, text=True, timeout=120)
        assert out.returncode == 0, out.stdout + out.stderr
        assert "largest |q - q_run| = 0" in out.stdout, out.stdout
    print("serve_python_test: ok")
finally:
    serve.terminate()
    serve.wait(timeout=10)
