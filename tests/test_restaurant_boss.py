"""The Boss node as an HTTP service: real uvicorn on 127.0.0.1 (an ephemeral port), httpx as the
client, SQLite on a temporary file. The dispatcher runs against tests/restaurant_fake_service.py
(same interface as simulation.Service) here; the subprocess tests run the real command."""

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager

import httpx
import numpy as np
import pytest
import uvicorn

from course_pkg.paths import repo_root
from course_pkg.restaurant import boss

sys.path.insert(0, os.path.dirname(__file__))
from restaurant_fake_service import FakeService  # noqa: E402

SECTION_V = [("reception", "table 1"), ("reception", "table 2"), ("meal", "table 3"), ("meal", "table 2"),
             ("plate", "table 3"), ("plate", "table 1")]


@contextmanager
def live(db, simulate=False, factory=None, speed=200.0):
    """The app under real uvicorn in a thread; yields (base url, app state holder)."""
    app = boss.create_app(db, simulate, speed=speed, service_factory=factory)
    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    server = uvicorn.Server(uvicorn.Config(app, log_level="warning"))
    th = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    th.start()
    deadline = time.monotonic() + 20
    while not server.started:
        assert time.monotonic() < deadline, "server did not start"
        time.sleep(0.01)
    try:
        yield f"http://127.0.0.1:{sock.getsockname()[1]}"
    finally:
        server.should_exit = True
        th.join(20)


def wait_for(client, oid, states, timeout=30.0):
    deadline = time.monotonic() + timeout
    while True:
        order = client.get(f"/orders/{oid}").json()
        if order["state"] in states:
            return order
        assert time.monotonic() < deadline, f"order {oid} still {order['state']}, waiting for {states}"
        time.sleep(0.02)


def test_post_is_idempotent_by_key_and_get_list_health(tmp_path):
    with live(tmp_path / "o.db") as url, httpx.Client(base_url=url) as c:
        assert c.get("/health").status_code == 200
        r = c.post("/orders", json={"kind": "meal", "table": "table 2", "key": "phone-1"})
        assert r.status_code == 201 and r.json()["state"] == "PENDING"
        oid = r.json()["id"]
        again = c.post("/orders", json={"kind": "meal", "table": "table 2", "key": "phone-1"})
        assert again.status_code == 200 and again.json() == {"id": oid, "state": "PENDING"}
        clash = c.post("/orders", json={"kind": "plate", "table": "table 2", "key": "phone-1"})
        assert clash.status_code == 409 and "phone-1" in clash.json()["detail"]
        order = c.get(f"/orders/{oid}").json()
        assert {k: order[k] for k in ("id", "kind", "table", "state", "robot", "feedback")} == {
            "id": oid, "kind": "meal", "table": "table 2", "state": "PENDING", "robot": None, "feedback": None}
        r2 = c.post("/orders", json={"kind": "reception", "table": [3.0, 3.0], "key": "phone-2"})
        assert r2.status_code == 201 and r2.json()["id"] == oid + 1     # the retries used up no id
        assert [o["id"] for o in c.get("/orders").json()["orders"]] == [oid, r2.json()["id"]]
        assert c.get("/orders/999").status_code == 404


def test_200_concurrent_posts_are_each_accepted_exactly_once(tmp_path):
    """200 different keys, each posted by two devices at once (400 requests, 16 threads):
    200 orders, one 201 per key, the retry gets 200 and the same id."""
    keys = [f"dev-{k}" for k in range(200)]
    with live(tmp_path / "o.db") as url, httpx.Client(base_url=url, timeout=30) as c:
        def post(key):
            r = c.post("/orders", json={"kind": SECTION_V[hash(key) % 6][0], "table": "table 3", "key": key})
            return key, r.status_code, r.json()["id"]

        with ThreadPoolExecutor(16) as pool:
            answers = list(pool.map(post, keys + keys[::-1]))
        orders = c.get("/orders").json()["orders"]
    by_key = {}
    for key, status, oid in answers:
        by_key.setdefault(key, []).append((status, oid))
    assert len(orders) == 200 and len({o["key"] for o in orders}) == 200
    assert all(sorted(s for s, _ in v) == [200, 201] and v[0][1] == v[1][1] for v in by_key.values())
    assert {o["key"]: o["id"] for o in orders} == {k: v[0][1] for k, v in by_key.items()}


_FLOOR = json.loads((repo_root() / "models" / "restaurant_world.json").read_text())
_WIDTH = _FLOOR["size"][0]
_MID = {w["name"]: [(w["a"][0] + w["b"][0]) / 2, (w["a"][1] + w["b"][1]) / 2] for w in _FLOOR["walls"]}

MALFORMED = [
    (b"{not json", 400, "not JSON"),
    (b'["kind", "meal"]', 422, "JSON object"),
    (json.dumps({"kind": "meal", "table": "table 1"}).encode(), 422, "lacks key"),
    (json.dumps({"kind": "meal", "table": "table 1", "key": "k", "x": 1}).encode(), 422, "unknown field"),
    (json.dumps({"kind": "dessert", "table": "table 1", "key": "k"}).encode(), 422, "unknown kind"),
    (json.dumps({"kind": "meal", "table": "table 9", "key": "k"}).encode(), 422, "unknown table"),
    (json.dumps({"kind": "meal", "table": "kitchen", "key": "k"}).encode(), 422, "unknown table"),
    (json.dumps({"kind": "meal", "table": [_WIDTH + 1.0, 2.0], "key": "k"}).encode(), 422, "outside the floor"),
    (json.dumps({"kind": "meal", "table": [-1.0, 2.0], "key": "k"}).encode(), 422, "outside the floor"),
    (json.dumps({"kind": "meal", "table": _MID["table 1"], "key": "k"}).encode(), 422, "inside an obstacle"),
    (json.dumps({"kind": "meal", "table": _MID["kitchen wall"], "key": "k"}).encode(), 422, "inside an obstacle"),
    (json.dumps({"kind": "meal", "table": [1.0], "key": "k"}).encode(), 422, "position [x, y]"),
    (json.dumps({"kind": "meal", "table": [True, 1.0], "key": "k"}).encode(), 422, "position [x, y]"),
    (json.dumps({"kind": "meal", "table": "table 1", "key": ""}).encode(), 422, "key must be"),
    (json.dumps({"kind": "meal", "table": "table 1", "key": 7}).encode(), 422, "key must be"),
    (json.dumps({"kind": None, "table": "table 1", "key": "k"}).encode(), 422, "unknown kind"),
]


def test_malformed_bodies_get_4xx_with_a_reason_and_create_nothing(tmp_path):
    with live(tmp_path / "o.db") as url, httpx.Client(base_url=url) as c:
        for body, status, reason in MALFORMED:
            r = c.post("/orders", content=body, headers={"content-type": "application/json"})
            assert (r.status_code, reason in r.json()["detail"]) == (status, True), (body, r.text)
        big = json.dumps({"kind": "meal", "table": "table 1", "key": "x" * (70 * 1024)}).encode()
        assert c.post("/orders", content=big).status_code == 413
        chunked = c.post("/orders", content=iter([big[:40000], big[40000:]]))   # no content-length
        assert chunked.status_code == 413
        assert c.get("/orders").json()["orders"] == []
        assert c.get("/orders/abc").status_code == 422
        assert c.post("/orders/5/cancel").status_code == 404


def test_cancel_without_robots_recalls_and_a_finished_order_gives_409(tmp_path):
    with live(tmp_path / "o.db") as url, httpx.Client(base_url=url) as c:
        oid = c.post("/orders", json={"kind": "plate", "table": "table 1", "key": "a"}).json()["id"]
        r = c.post(f"/orders/{oid}/cancel")
        assert r.status_code == 202 and r.json()["state"] == "RECALLED"
        assert c.post(f"/orders/{oid}/cancel").status_code == 409
        order = c.get(f"/orders/{oid}").json()
        assert [h["event"] for h in order["history"]] == ["cancel_request", "cancel"]
        assert order["result"]["state"] == "RECALLED"


def test_simulated_orders_go_pending_active_succeeded_and_a_bad_goal_is_rejected(tmp_path):
    with live(tmp_path / "o.db", simulate=True, factory=FakeService, speed=40.0) as url, httpx.Client(base_url=url) as c:
        ids = [c.post("/orders", json={"kind": k, "table": t, "key": f"v{i}"}).json()["id"]
               for i, (k, t) in enumerate(SECTION_V)]
        bad = c.post("/orders", json={"kind": "meal", "table": [3.0, 3.0], "key": "bad"}).json()["id"]
        running = wait_for(c, ids[0], {"ACTIVE"})
        assert running["robot"] in ("R1", "R2", "R3") and running["feedback"]["distance_left"] > 0
        done = [wait_for(c, oid, {"SUCCEEDED"}, 60) for oid in ids]
        rejected = wait_for(c, bad, {"REJECTED"})
    assert all([h["event"] for h in o["history"]] == ["accept", "succeed"] for o in done)
    assert all(o["result"] == {"state": "SUCCEEDED", "text": ""} for o in done)
    assert "unreachable" in rejected["reason"] and [h["event"] for h in rejected["history"]] == ["reject"]


def test_cancel_preempts_a_running_goal_and_the_robot_returns_to_standby(tmp_path):
    sims = []

    def factory():
        sims.append(FakeService())
        return sims[-1]

    with live(tmp_path / "o.db", simulate=True, factory=factory, speed=50.0) as url, \
            httpx.Client(base_url=url) as c:
        oid = c.post("/orders", json={"kind": "plate", "table": "table 3", "key": "p"}).json()["id"]
        robot = wait_for(c, oid, {"ACTIVE"})["robot"]
        r = c.post(f"/orders/{oid}/cancel")
        assert r.status_code == 202 and r.json()["state"] == "PREEMPTING"
        order = wait_for(c, oid, {"PREEMPTED"})
        assert [h["event"] for h in order["history"]] == ["accept", "cancel_request", "cancel"]
        assert c.post(f"/orders/{oid}/cancel").status_code == 409
        k = int(robot[1:]) - 1
        deadline = time.monotonic() + 30
        while not (sims[0].pos[k] == sims[0].home[k]).all():
            assert time.monotonic() < deadline, "the robot did not return to standby"
            time.sleep(0.02)


def test_recovery_rule_aborts_active_finishes_cancels_and_keeps_pending(tmp_path):
    db = tmp_path / "o.db"
    s = boss.Store(db)
    ids = [s.create(f"k{i}", "meal", "table 1")[0]["id"] for i in range(5)]
    s.transition(ids[1], "accept")
    s.transition(ids[2], "accept")
    s.transition(ids[2], "cancel_request")
    s.transition(ids[3], "cancel_request")
    s.transition(ids[4], "accept")
    s.transition(ids[4], "succeed")
    s.close()
    s = boss.Store(db)
    states = [s.get(i)["state"] for i in ids]
    assert states == ["PENDING", "ABORTED", "PREEMPTED", "RECALLED", "SUCCEEDED"]
    assert s.get(ids[1])["reason"] == boss.RESTART_REASON
    assert s.recovered == {"ACTIVE": [ids[1]], "PREEMPTING": [ids[2]], "RECALLING": [ids[3]]}
    assert s.run == 2 and s.get(ids[1])["history"][-1]["run"] == 2
    with pytest.raises(ValueError, match="SUCCEEDED"):
        s.transition(ids[4], "abort")


def _start(db, *extra):
    proc = subprocess.Popen([sys.executable, "-m", "course_pkg", "restaurant", "serve", "--port", "0",
                             "--db", str(db), *extra], cwd=repo_root(), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline()
    assert line.startswith("boss node listening on http://127.0.0.1:"), (line, proc.stderr.read())
    url = line.split()[-1]
    deadline = time.monotonic() + 30
    while True:
        try:
            if httpx.get(url + "/health").status_code == 200:
                return proc, url
        except httpx.TransportError:
            pass
        assert time.monotonic() < deadline
        time.sleep(0.05)


def test_kill_9_and_restart_on_the_same_db_keeps_every_accepted_order(tmp_path):
    db = tmp_path / "orders.db"
    proc, url = _start(db)
    try:
        with httpx.Client(base_url=url) as c:
            accepted = {f"d{k}": c.post("/orders", json={"kind": "meal", "table": "table 2", "key": f"d{k}"}).json()["id"]
                        for k in range(30)}
            assert c.post(f"/orders/{accepted['d3']}/cancel").json()["state"] == "RECALLED"
    finally:
        os.kill(proc.pid, signal.SIGKILL)       # no shutdown, no commit at exit
        proc.wait(10)
    proc, url = _start(db)
    try:
        with httpx.Client(base_url=url) as c:
            orders = {o["key"]: o for o in c.get("/orders").json()["orders"]}
            assert {k: o["id"] for k, o in orders.items()} == accepted
            assert orders["d3"]["state"] == "RECALLED"
            assert all(o["state"] == "PENDING" for k, o in orders.items() if k != "d3")
            retry = c.post("/orders", json={"kind": "meal", "table": "table 2", "key": "d7"})
            assert retry.status_code == 200 and retry.json()["id"] == accepted["d7"]
            assert c.get("/health").json()["run"] == 2
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(20)


def test_serve_refuses_a_bad_port():
    with pytest.raises(ValueError, match="port"):
        boss.serve(70000, "x.db")


# --------------------------------------------------------------------------- with the chapter's simulation

def test_cancel_preempts_a_running_goal_of_the_pymunk_service_and_the_robot_goes_home(tmp_path):
    from course_pkg.restaurant.simulation import Service

    sims = []

    def factory():
        sims.append(Service())
        return sims[-1]

    with live(tmp_path / "o.db", simulate=True, factory=factory, speed=100.0) as url, httpx.Client(base_url=url) as c:
        oid = c.post("/orders", json={"kind": "plate", "table": "table 3", "key": "p"}).json()["id"]
        running = wait_for(c, oid, {"ACTIVE"}, 60)
        sim = sims[0]
        k = sim.names.index(running["robot"])
        deadline = time.monotonic() + 60
        while np.hypot(*(sim.robots[k].pose[:2] - sim.robots[k].home[0])) < 0.5:   # let it drive off
            assert time.monotonic() < deadline
            time.sleep(0.05)
        r = c.post(f"/orders/{oid}/cancel")
        assert r.status_code == 202 and r.json()["state"] == "PREEMPTING"
        order = wait_for(c, oid, {"PREEMPTED"}, 60)
        assert [h["event"] for h in order["history"]] == ["accept", "cancel_request", "cancel"]
        assert sim.robots[k].task is None                  # it dropped the task at once
        deadline = time.monotonic() + 120
        while not sim.quiescent:                           # every robot idle at its standby spot
            assert time.monotonic() < deadline, "the robot did not return to standby"
            time.sleep(0.1)


def test_end_to_end_simulate_subprocess_to_succeeded_and_a_bad_goal_is_rejected_while_others_go_on(tmp_path):
    with boss.ServerProcess(tmp_path / "o.db", simulate=True, speed=100.0) as server, \
            httpx.Client(base_url=server.url) as c:
        good = c.post("/orders", json={"kind": "reception", "table": "table 1", "key": "door"}).json()["id"]
        # 0.02 m of clearance from the west wall: on the floor (201), but too close for the planner
        bad = c.post("/orders", json={"kind": "meal", "table": [0.15, 3.0], "key": "wall"})
        assert bad.status_code == 201
        rejected = wait_for(c, bad.json()["id"], {"REJECTED", "ABORTED"}, 60)
        assert rejected["reason"] and rejected["result"]["state"] == rejected["state"]
        seen = {wait_for(c, good, {"ACTIVE", "SUCCEEDED"}, 60)["state"]}
        done = wait_for(c, good, {"SUCCEEDED"}, 120)
        assert c.get("/health").json()["sim_time"] > 0
    assert [h["event"] for h in done["history"]] == ["accept", "succeed"] and done["robot"] in ("R1", "R2", "R3")
    assert seen <= {"ACTIVE", "SUCCEEDED"}


def test_kill_restart_run_mid_service_loses_nothing_and_serves_nothing_twice():
    out = boss.kill_restart_run(boss.SECTION_V_ORDERS[:4])
    assert out["accepted"] == 4 and out["unfinished"] == 0
    assert out["states_at_kill"].get("ACTIVE", 0) >= 1 and out["states_at_kill"].get("SUCCEEDED", 0) >= 1
    assert out["lost"] == 0 and out["served_twice"] == 0 and out["duplicates"] == 0
    assert out["aborted_at_restart"] == out["states_at_kill"]["ACTIVE"]   # the recovery rule, and only it
    assert out["succeeded"] + out["aborted_at_restart"] == 4


def test_the_command_refuses_a_bad_port_with_exit_code_2(tmp_path):
    done = subprocess.run([sys.executable, "-m", "course_pkg", "restaurant", "serve", "--port", "70000",
                           "--db", str(tmp_path / "o.db")], cwd=repo_root(), capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 2 and "port must be an integer in 0-65535" in done.stderr
    assert not (tmp_path / "o.db").exists()


def test_the_counts_see_a_lost_order_a_second_dispatch_and_a_duplicate():
    """What a wrong Boss node would give: re-queueing ACTIVE orders at a restart (two accepts),
    forgetting an order, or not keeping the key (a second order on the retry)."""
    accepted = {"a": 1, "b": 2, "c": 3}
    final = [{"key": "a", "id": 1}, {"key": "c", "id": 3}, {"key": "c2", "id": 4}]
    history = {1: [{"event": "accept"}, {"event": "accept"}, {"event": "succeed"}],
               3: [{"event": "accept"}, {"event": "succeed"}], 4: []}
    retries = {"a": (200, 1), "b": (201, 5), "c": (200, 3)}
    assert boss.count_lost_and_twice(accepted, retries, final, history) == {
        "lost": 1, "served_twice": 2, "duplicates": 1}
    clean = {1: history[3], 3: history[3]}
    assert boss.count_lost_and_twice({"a": 1, "c": 3}, {"a": (200, 1), "c": (200, 3)}, final, clean) == {
        "lost": 0, "served_twice": 0, "duplicates": 0}
