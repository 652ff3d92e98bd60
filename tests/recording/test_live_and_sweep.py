"""Live streaming (--connect to a receiver started here, --spawn through a headless
stand-in viewer on PATH), the sweep recording, and the physics speeds/walls."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from recording_helpers import read_rrd, rerun_cli

from mrta.cli import main
from mrta.errors import MrtaError
from mrta.recording import layout as L
from mrta.recording.recorder import grpc_url

SMALL = ("name: t\nteam:\n  n_robots: 3\ntasks:\n  per_robot: 4\nlearning:\n  learning_auctions: 30\n"
         "experiment:\n  n_poor: [1]\n")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


HANG_GUARD = 120.0  # s: only ends a hung wait; never a speed check (CI is a loaded 2-core box)


def wait_listening(port: int, proc: subprocess.Popen, timeout: float = HANG_GUARD) -> None:
    """Fail (not skip) if the receiver dies or does not listen: the rerun CLI is a declared
    dependency (``rerun_cli`` skips only when it is absent)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        assert proc.poll() is None, f"rerun receiver exited with {proc.returncode}"
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.2)
    raise AssertionError(f"rerun receiver did not listen on {port} within {timeout} s")


def stop(proc: subprocess.Popen) -> None:
    """Ctrl-C the receiver (it then finishes its .rrd) and reap it."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=HANG_GUARD)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def wait_for_data(path: Path, entity: str, timeout: float = HANG_GUARD,
                  card_text: str | None = None) -> dict:
    """What a running receiver has saved to ``path`` once ``entity`` is there (and, if
    ``card_text`` is given, the episode card holds it: the final card, which arrives after
    the data rows)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            data = read_rrd(path)
            cards = data.get(L.EPISODE, {}).get("static_columns", {}).get("TextDocument:text")
            if entity in data and (card_text is None or (cards and card_text in cards[0][0])):
                return data
        except Exception:  # noqa: BLE001 - file still being written
            pass
        time.sleep(0.3)
    raise AssertionError(f"{entity} never arrived in {path}")


def test_grpc_url_forms():
    assert grpc_url("9877") == "rerun+http://127.0.0.1:9877/proxy"
    assert grpc_url("10.0.0.2:9000") == "rerun+http://10.0.0.2:9000/proxy"
    assert grpc_url("rerun+http://h:1/proxy") == "rerun+http://h:1/proxy"
    with pytest.raises(MrtaError, match="--connect"):
        grpc_url("localhost")


def test_connect_streams_to_a_running_receiver(tmp_path, capsys):
    """`rerun --port P --save F` (the SDK's gRPC receiver, headless) on loopback."""
    cfg_path = tmp_path / "c.yaml"
    cfg_path.write_text(SMALL, encoding="utf-8")
    port, saved = free_port(), tmp_path / "received.rrd"
    proc = subprocess.Popen([rerun_cli(), "--bind", "127.0.0.1", "--port",
                             str(port), "--save", str(saved)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        wait_listening(port, proc)
        assert main(["episode", str(cfg_path), "--mu", "2", "--poor", "1", "--strategy", "naive",
                     "--connect", f"127.0.0.1:{port}", "--record", str(tmp_path / "f.rrd")]) == 0
        doc = json.loads(capsys.readouterr().out)
        # the stream is sent when main returns, but the receiver may still be saving it
        wait_for_data(saved, L.EPISODE, card_text=f"score {doc['score']:.5f}")
    finally:
        stop(proc)  # the receiver finishes its .rrd on Ctrl-C: read it once, whole
    data = read_rrd(saved)
    assert data["/__properties"]["static_columns"]["RecordingInfo:name"][0] == \
        ["naive mu=2 poor=1 run 0 kinematic"]
    assert f"score {doc['score']:.5f}" in data[L.EPISODE]["static_columns"]["TextDocument:text"][0][0]
    assert data[L.ROBOTS]["rows"] > 0
    assert read_rrd(tmp_path / "f.rrd")[L.ROBOTS]["columns"] == data[L.ROBOTS]["columns"]


def test_spawn_starts_a_viewer_and_streams(tmp_path, monkeypatch, capsys):
    """--spawn runs `rerun` from PATH; a stand-in that adds --save (no display here)
    receives the stream like the real viewer would."""
    saved, pidfile = tmp_path / "spawned.rrd", tmp_path / "viewer.pid"
    bindir = tmp_path / "bin"
    bindir.mkdir()
    stub = bindir / "rerun"
    stub.write_text(f"#!/bin/sh\necho $$ > {pidfile}\nexec {rerun_cli()} --bind 127.0.0.1 "
                    f"--save {saved} \"$@\"\n", encoding="utf-8")
    stub.chmod(0o755)
    monkeypatch.setenv("PATH", f"{bindir}{os.pathsep}{os.environ['PATH']}")
    cfg_path = tmp_path / "c.yaml"
    cfg_path.write_text(SMALL, encoding="utf-8")
    port = free_port()
    try:
        assert main(["episode", str(cfg_path), "--mu", "2", "--poor", "1", "--strategy",
                     "policy_learner", "--spawn", str(port)]) == 0
        capsys.readouterr()
        data = wait_for_data(saved, L.EPISODE)
    finally:
        if pidfile.exists():
            pid = int(pidfile.read_text().strip())
            try:
                os.kill(pid, signal.SIGINT)
                for _ in range(20):  # clean-up only: a viewer still there after 2 s is killed
                    os.kill(pid, 0)
                    time.sleep(0.1)
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
    assert data["/__properties"]["static_columns"]["RecordingInfo:name"][0] == \
        ["policy_learner mu=2 poor=1 run 0 kinematic"]
    assert read_rrd(saved, blueprint=True)  # the layout came along


def test_bad_live_arguments(tmp_path, capsys):
    cfg_path = tmp_path / "c.yaml"
    cfg_path.write_text(SMALL, encoding="utf-8")
    args = ["episode", str(cfg_path), "--mu", "2", "--poor", "1", "--strategy", "naive"]
    assert main([*args, "--connect", "nohost"]) == 2
    assert "--connect: expected HOST:PORT" in capsys.readouterr().err
    assert main([*args, "--spawn", "70000"]) == 2
    assert "--spawn: expected a port 1..65535" in capsys.readouterr().err


def test_unwritable_recording_is_a_one_line_error(tmp_path, capsys):
    """The file sink is set in the recording thread; a path that cannot be written still
    fails up front with one line (exit 2), before the episode runs."""
    cfg_path = tmp_path / "c.yaml"
    cfg_path.write_text(SMALL, encoding="utf-8")
    folder = tmp_path / "x.rrd"
    folder.mkdir()
    assert main(["episode", str(cfg_path), "--mu", "2", "--poor", "1", "--strategy", "naive",
                 "--record", str(folder)]) == 2
    cap = capsys.readouterr()
    err = cap.err.strip().splitlines()
    assert err[-1].startswith(f"mrta: error: {folder}: cannot write the recording")
    assert "Traceback" not in cap.err and cap.out == ""


def test_sweep_recording(tmp_path):
    cfg_path = tmp_path / "c.yaml"
    cfg_path.write_text(SMALL.replace("  n_poor: [1]\n", "  mus: [2.0]\n  n_poor: [1, 2]\n  runs: 3\n"
                        "  strategies: [naive, policy_learner]\n"), encoding="utf-8")
    out, rrd = tmp_path / "res", tmp_path / "sweep.rrd"
    assert main(["-q", "run", str(cfg_path), "--out", str(out), "--workers", "1", "--no-progress",
                 "--record-summary", str(rrd)]) == 0
    data = read_rrd(rrd)
    trace = (out / "learning_trace.csv").read_text(encoding="utf-8").splitlines()[1:]
    for poor in (1, 2):
        cell = f"/cells/mu2_poor{poor}"
        for i in range(3):
            rows = [r.split(",") for r in trace if r.split(",")[1] == str(poor) and r.split(",")[2] == str(i)]
            e = data[f"{cell}/theta/robot_{i}"]
            assert e["columns"]["step"] == [int(r[3]) for r in rows]  # evaluations
            assert [v[0] for v in e["columns"]["Scalars:scalars"]] == pytest.approx([float(r[4]) for r in rows])
        for s in ("naive", "policy_learner"):
            sc = data[f"{cell}/score/{s}"]
            assert sc["columns"]["step"] == [0, 1, 2]
    runs = (out / "runs.csv").read_text(encoding="utf-8").splitlines()
    head = runs[0].split(",")
    first = dict(zip(head, runs[1].split(",")))
    got = data[f"/cells/mu2_poor{first['n_poor']}/score/{first['strategy']}"]
    assert got["columns"]["Scalars:scalars"][int(first["run"])][0] == pytest.approx(float(first["score"]))
    assert "| 2 | 1 | naive |" in data["/summary"]["static_columns"]["TextDocument:text"][0][0]
    bp = read_rrd(rrd, blueprint=True)
    names = [v["columns"]["ViewBlueprint:display_name"][0][0] for v in bp.values()
             if "ViewBlueprint:display_name" in v["columns"]]
    assert "mu=2 poor=1: theta vs evaluations" in names and "mu=2 poor=2: score per run" in names


@pytest.mark.slow
def test_physics_speeds_and_walls(tmp_path, capsys):
    cfg_path = tmp_path / "p.yaml"
    cfg_path.write_text("name: p\nbackend: physics\narena:\n  size: 12.0\n  walls: true\nteam:\n"
                        "  n_robots: 2\ntasks:\n  per_robot: 2\nlearning:\n  learning_auctions: 4\n"
                        "experiment:\n  n_poor: [1]\n",
                        encoding="utf-8")
    out = tmp_path / "p.rrd"
    assert main(["episode", str(cfg_path), "--mu", "2", "--poor", "1", "--strategy", "naive",
                 "--record", str(out)]) == 0
    capsys.readouterr()
    data = read_rrd(out)
    assert L.WALLS + "/boxes" in data
    sp = np.asarray(data[L.speed_path(0)]["columns"]["Scalars:scalars"], dtype=float)  # (m, 3)
    assert sp.shape[1] == 3 and sp[:, 0].max() > 0.3  # commanded forward speed, m/s
    moving = sp[:, 0] > 0.3
    # measured speeds follow the commands when the wheels grip, but they are measured (from
    # PyBullet's joint and base velocities), not the command echoed: they lag on speed changes
    assert np.median(np.abs(sp[moving, 1] - sp[moving, 0])) < 0.1
    assert np.median(np.abs(sp[moving, 2] - sp[moving, 1])) < 0.1
    assert np.abs(sp[:, 1] - sp[:, 0]).max() > 0.05
    assert np.abs(sp[:, 2] - sp[:, 0]).max() > 1e-3
    bp = read_rrd(out, blueprint=True)
    names = [v["columns"]["ViewBlueprint:display_name"][0][0] for v in bp.values()
             if "ViewBlueprint:display_name" in v["columns"]]
    assert "R0 speed (m/s)" in names and "R1 speed (m/s)" in names


def test_connect_to_nobody_is_a_one_line_error(tmp_path, capsys):
    cfg_path = tmp_path / "c.yaml"
    cfg_path.write_text(SMALL, encoding="utf-8")
    port = free_port()  # nothing listens there
    assert main(["episode", str(cfg_path), "--mu", "2", "--poor", "1", "--strategy", "naive",
                 "--connect", str(port)]) == 2
    err = capsys.readouterr().err
    assert "mrta: error: recording: could not deliver the recording to the viewer" in err
    assert "Traceback" not in err
