"""The README's way of working the exercises: `jupyter lab exercises/` (and the classic-style
Notebook 7) start from the course's venv, list the exercise notebooks, and run one on the venv's
kernel. Each server runs on 127.0.0.1 on a free port with a random token, and is stopped."""

from __future__ import annotations

import json
import os
import secrets
import tempfile
import socket
import subprocess
import sys
import time
import urllib.request
import uuid
from pathlib import Path

import nbformat
import pytest

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    def __init__(self, app: str, root: Path):
        self.port, self.token = _free_port(), secrets.token_hex(16)
        self.url = f"http://127.0.0.1:{self.port}"
        # Jupyter refuses to run as root without --allow-root (CI and containers run as root).
        root_flag = ["--allow-root"] if os.geteuid() == 0 else []
        self.log = tempfile.TemporaryFile(mode="w+")
        self.proc = subprocess.Popen(
            [str(BIN / "jupyter"), app, "--no-browser", "--ip=127.0.0.1", f"--port={self.port}",
             "--ServerApp.port_retries=0", f"--IdentityProvider.token={self.token}",
             f"--ServerApp.root_dir={root}", *root_flag],
            stdout=subprocess.DEVNULL, stderr=self.log, text=True)
        deadline = time.monotonic() + 60
        while True:
            if self.proc.poll() is not None:
                self.log.seek(0)
                raise AssertionError(f"jupyter {app} exited: {self.log.read()[-2000:]}")
            try:
                self.get("/api/status")
                return
            except OSError:
                if time.monotonic() > deadline:
                    self.stop()
                    raise AssertionError(f"jupyter {app} did not answer within 60 s")
                time.sleep(0.3)

    def request(self, method: str, path: str, body=None):
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(self.url + path, data=data, method=method,
                                     headers={"Authorization": f"token {self.token}",
                                              "Content-Type": "application/json"})
        with urllib.request.urlopen(req, timeout=20) as r:
            raw = r.read()
            return r.status, (json.loads(raw) if raw and r.headers.get_content_type() == "application/json" else raw)

    def get(self, path: str):
        return self.request("GET", path)

    def stop(self):
        self.proc.terminate()
        try:
            self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


@pytest.fixture(scope="module")
def lab():
    server = Server("lab", ROOT / "exercises")
    yield server
    server.stop()


def _run_cells(server: Server, kernel_id: str, sources: list[str]) -> tuple[list[str], list[dict]]:
    """Send each source to the kernel over its websocket; return stdout texts and error replies."""
    import websocket

    ws = websocket.create_connection(
        f"ws://127.0.0.1:{server.port}/api/kernels/{kernel_id}/channels?token={server.token}", timeout=120)
    out, errors = [], []
    try:
        for src in sources:
            msg_id = uuid.uuid4().hex
            ws.send(json.dumps({
                "header": {"msg_id": msg_id, "username": "test", "session": uuid.uuid4().hex,
                           "msg_type": "execute_request", "version": "5.3"},
                "parent_header": {}, "metadata": {}, "channel": "shell",
                "content": {"code": src, "silent": False, "store_history": True,
                            "user_expressions": {}, "allow_stdin": False, "stop_on_error": True}}))
            # A cell is done when its shell reply has come AND its output channel went idle: the
            # two channels are independent, so output may arrive after the reply.
            replied = idle = False
            while not (replied and idle):
                m = json.loads(ws.recv())
                if m.get("parent_header", {}).get("msg_id") != msg_id:
                    continue
                kind = m["header"]["msg_type"]
                if kind == "stream":
                    out.append(m["content"]["text"])
                elif kind == "error":
                    errors.append({"source": src[:200], "ename": m["content"]["ename"]})
                elif kind == "execute_reply":
                    replied = True
                elif kind == "status" and m["content"].get("execution_state") == "idle":
                    idle = True
    finally:
        ws.close()
    return out, errors


def test_lab_lists_the_exercises_and_runs_one_on_the_venv_kernel(lab):
    status, listing = lab.get("/api/contents/")
    assert status == 200
    names = {item["name"] for item in listing["content"]}
    expected = {p.name for p in (ROOT / "exercises").glob("*.ipynb")}
    assert expected and expected <= names

    status, specs = lab.get("/api/kernelspecs")
    assert "python3" in specs["kernelspecs"]

    status, session = lab.request("POST", "/api/sessions",
                                  {"path": "tools.ipynb", "type": "notebook", "name": "tools.ipynb",
                                   "kernel": {"name": "python3"}})
    assert status == 201
    kernel_id = session["kernel"]["id"]
    try:
        nb = nbformat.read(ROOT / "exercises" / "tools.ipynb", as_version=4)
        cells = [c.source for c in nb.cells if c.cell_type == "code"]
        out, errors = _run_cells(lab, kernel_id, ["import sys; print(sys.prefix)"] + cells)
        assert out[0].strip() == sys.prefix, "the kernel is not the course's venv"
        assert not errors, f"exercise notebook raised on the venv kernel: {errors}"
        text = "".join(out)
        assert "not attempted" in text  # the checker ran and reported the stubs
    finally:
        lab.request("DELETE", f"/api/sessions/{session['id']}")


def test_lab_serves_its_user_interface(lab):
    status, page = lab.get("/lab")
    assert status == 200 and b"JupyterLab" in page


def test_notebook_7_starts_and_serves_the_tree():
    server = Server("notebook", ROOT / "exercises")
    try:
        status, page = server.get("/tree")
        assert status == 200 and b"Jupyter Notebook" in page
        status, listing = server.get("/api/contents/")
        assert "tools.ipynb" in {i["name"] for i in listing["content"]}
    finally:
        server.stop()
