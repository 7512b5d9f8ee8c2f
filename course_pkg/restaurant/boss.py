"""Section II, Figs. 3-5: the Boss node as a real HTTP service (FastAPI served by uvicorn on
127.0.0.1), with its orders in SQLite, handing them to the robots through the action protocol.

The paper's end devices (laptops, phones) send requests to the Boss node over IoT; the Boss node
queues them and sends each to a robot as an actionlib goal (:mod:`course_pkg.restaurant.actions`).
Here the end devices speak HTTP/JSON:

==========================  ===============================================================
``POST /orders``            body ``{"kind": "reception" | "meal" | "plate", "table": <point>,
                            "key": <client key>}`` → 201 ``{"id", "state": "PENDING"}``; the same
                            ``key`` again → 200 with the same id (a device that retries after a
                            timeout never makes a second order); the same key with another kind
                            or table → 409
``GET /orders/{id}``        ``{"id", "kind", "table", "state", "robot", "feedback", "reason",
                            "result", "history"}``; unknown id → 404
``GET /orders``             ``{"orders": [...]}``, all of them in id order
``POST /orders/{id}/cancel``  202 and the state (RECALLING/RECALLED for a goal no robot has begun,
                            PREEMPTING for a running one); 409 once the order is finished
``GET /health``             200 ``{"status": "ok", ...}``
==========================  ===============================================================

``<point>`` is a table's name (``"table 1"`` …, ``models/restaurant_world.json``) or a position
``[x, y]`` (m) on the floor. A body that is not JSON → 400; a JSON body of the wrong shape, an
unknown kind or table, a position outside the floor or inside an obstacle → 422 with the reason in
``detail``; a body over 64 KB → 413.

**Durability.** An order is committed to SQLite (the standard library's ``sqlite3``; WAL journal,
``synchronous=FULL``) before its 201 is sent, and so is every state change. The client key is a
UNIQUE column, and the look-up and the insert are one ``BEGIN IMMEDIATE`` transaction: concurrent
retries of one key are serialised by the database (other processes on the file included).

**Recovery rule** (at every start, in one transaction, before the first request is served):

* PENDING orders stay PENDING and are dispatched again: no robot ever began them.
* ACTIVE orders are ABORTED with the reason "the Boss node restarted while a robot was serving
  it". Re-queueing them would risk serving twice (the robot may have delivered the meal just before
  the crash), and actionlib has no ACTIVE → PENDING transition; the device sees ABORTED and may
  order again under a new key. At most once, never twice.
* PREEMPTING → PREEMPTED and RECALLING → RECALLED: their cancel had been requested, and the robots
  of a new run do not have them.

Every transition is appended to an ``events`` table with the run (server start) it happened in;
:func:`kill_restart_run` counts, from that log, the orders a robot accepted more than once.

**With --simulate** a dispatcher thread owns a step-wise simulation of the three robots (the
``Service`` interface: ``submit(goal_id, kind, point)`` raising ValueError(reason) for a goal it
cannot serve, ``cancel(goal_id) -> bool``, ``step(dt) -> events``, ``time``). It submits every
PENDING order, turns the simulation's events into transitions (accept → ACTIVE, succeed, abort,
cancel), keeps the latest feedback, and advances the simulation ``speed`` times faster than the
wall clock (as fast as the CPU allows when it cannot keep up). Without --simulate the orders wait,
PENDING, for robots that do not exist; a cancel recalls them at once.
"""

from __future__ import annotations

import json
import math
import signal
import socket
import sqlite3
import subprocess
import sys
import tempfile
import threading
import time
from collections import Counter
from contextlib import asynccontextmanager
from pathlib import Path

from fastapi import FastAPI, Request
from fastapi.responses import JSONResponse
from starlette.concurrency import run_in_threadpool

from course_pkg.restaurant.actions import EVENTS, Feedback, GoalState, next_state
from course_pkg.restaurant.world import load_restaurant
from course_pkg.validation import positive

#: The body's ``kind`` → the kind of task the robots serve (``models/restaurant_world.json``).
KINDS = {"reception": "reception", "meal": "meal delivery", "plate": "plate retrieval"}
#: Largest request body (bytes) ``POST /orders`` reads: beyond it, 413.
MAX_BODY = 64 * 1024
#: Longest client key (characters).
MAX_KEY = 200
#: Simulated seconds per wall second with --simulate (default).
DEFAULT_SPEED = 20.0
#: Simulation step (s): the robots' control period.
SIM_DT = 0.1
#: Reason given to ACTIVE orders at a restart (see the recovery rule).
RESTART_REASON = "the Boss node restarted while a robot was serving it; not resent, so never served twice"


# --------------------------------------------------------------------------- the floor

def _floor_checker(restaurant=None):
    """``check(table) -> (point, reason)``: the goal point the robots get (a table's name, or an
    (x, y) tuple), or None and why it is refused."""
    r = restaurant or load_restaurant()
    width, height = r.data["size"]
    radius = float(r.data["robots"]["radius"])
    tables = sorted(name for name in r.task_points if name.startswith("table"))

    def check(table):
        if isinstance(table, str):
            if table in tables:
                return table, None
            return None, f"unknown table {table!r}; tables: {', '.join(tables)}"
        if (isinstance(table, list) and len(table) == 2
                and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in table)):
            x, y = float(table[0]), float(table[1])
            if not (math.isfinite(x) and math.isfinite(y)):
                return None, f"table position must be finite, got {table!r}"
            if not (radius <= x <= width - radius and radius <= y <= height - radius):
                return None, (f"table position ({x:g}, {y:g}) m is outside the floor "
                              f"(0-{width:g} m by 0-{height:g} m, less the robot radius {radius:g} m)")
            from course_pkg.restaurant.path import clearance   # robot disc to the walls' surfaces
            c = float(clearance([x, y], r.walls, robot_radius=radius))
            if c < 0:
                return None, (f"table position ({x:g}, {y:g}) m is inside an obstacle "
                              f"(a robot there would overlap a wall by {-c:.3f} m)")
            return (x, y), None
        return None, f"table must be a table's name or a position [x, y] in m, got {table!r}"

    return check


# --------------------------------------------------------------------------- the store

_SCHEMA = """
CREATE TABLE IF NOT EXISTS orders (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    key TEXT NOT NULL UNIQUE,
    kind TEXT NOT NULL,
    target TEXT NOT NULL,            -- the body's table, as JSON
    state TEXT NOT NULL,
    robot TEXT,
    reason TEXT NOT NULL DEFAULT '',
    created REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS events (
    seq INTEGER PRIMARY KEY AUTOINCREMENT,
    order_id INTEGER NOT NULL REFERENCES orders(id),
    run INTEGER NOT NULL,
    event TEXT NOT NULL,
    state TEXT NOT NULL,             -- the state it led to
    text TEXT NOT NULL DEFAULT '',
    sim_time REAL,
    wall REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS runs (
    run INTEGER PRIMARY KEY AUTOINCREMENT,
    started REAL NOT NULL,
    recovered TEXT NOT NULL DEFAULT '{}'
);
"""


class Store:
    """The orders in SQLite (WAL, synchronous=FULL): one connection, one lock, every change a
    committed transaction before the caller returns. Opening it starts a new run and applies the
    recovery rule (module docstring); ``recovered`` says what it did."""

    def __init__(self, path):
        self.path = str(path)
        self._lock = threading.Lock()
        self._db = sqlite3.connect(self.path, check_same_thread=False, isolation_level=None)
        self._db.row_factory = sqlite3.Row
        mode = self._db.execute("PRAGMA journal_mode=WAL").fetchone()[0]
        if mode.lower() != "wal":
            raise ValueError(f"db {self.path!r} cannot use the WAL journal (got {mode!r})")
        self._db.execute("PRAGMA synchronous=FULL")
        self._db.execute("PRAGMA busy_timeout=5000")
        self._db.executescript(_SCHEMA)
        with self._lock, self._tx():
            self.run = self._db.execute("INSERT INTO runs (started) VALUES (?)", (time.time(),)).lastrowid
            self.recovered = self._recover()
            self._db.execute("UPDATE runs SET recovered = ? WHERE run = ?", (json.dumps(self.recovered), self.run))

    def _tx(self):
        db = self._db

        class _Tx:
            def __enter__(self):
                db.execute("BEGIN IMMEDIATE")

            def __exit__(self, exc_type, exc, tb):
                db.execute("COMMIT" if exc_type is None else "ROLLBACK")
                return False

        return _Tx()

    def _recover(self) -> dict:
        rule = {GoalState.ACTIVE.name: ("abort", RESTART_REASON),
                GoalState.PREEMPTING.name: ("cancel", "cancelled; the Boss node restarted before the robot stopped"),
                GoalState.RECALLING.name: ("cancel", "cancelled; the Boss node restarted before it was recalled")}
        done = {}
        for state, (event, text) in rule.items():
            ids = [row[0] for row in self._db.execute("SELECT id FROM orders WHERE state = ?", (state,))]
            for oid in ids:
                self._transition(oid, event, text, None)
            if ids:
                done[state] = ids
        return done

    def close(self) -> None:
        with self._lock:
            self._db.close()

    # -- orders
    def create(self, key: str, kind: str, table) -> tuple[dict, bool]:
        """(the order, True) for a new key; (the existing order, False) for a known one. ValueError
        when the key is known with another kind or table."""
        target = json.dumps(table)
        with self._lock, self._tx():
            # look first: a conflicting INSERT would still use up an AUTOINCREMENT id (a gap in the ids)
            row = self._db.execute("SELECT * FROM orders WHERE key = ?", (key,)).fetchone()
            created = row is None
            if created:
                self._db.execute("INSERT INTO orders (key, kind, target, state, created) VALUES (?, ?, ?, ?, ?)",
                                 (key, kind, target, GoalState.PENDING.name, time.time()))
                row = self._db.execute("SELECT * FROM orders WHERE key = ?", (key,)).fetchone()
        if not created and (row["kind"], row["target"]) != (kind, target):
            raise ValueError(f"key {key!r} was already used for order {row['id']} "
                             f"({row['kind']} to {json.loads(row['target'])!r})")
        return self._order(row), created

    def get(self, oid: int) -> dict | None:
        with self._lock:
            row = self._db.execute("SELECT * FROM orders WHERE id = ?", (oid,)).fetchone()
            history = [dict(r) for r in self._db.execute(
                "SELECT run, event, state, text, sim_time FROM events WHERE order_id = ? ORDER BY seq", (oid,))]
        if row is None:
            return None
        return self._order(row) | {"history": history}

    def all(self) -> list[dict]:
        with self._lock:
            rows = self._db.execute("SELECT * FROM orders ORDER BY id").fetchall()
        return [self._order(r) for r in rows]

    def with_state(self, *states: GoalState) -> list[dict]:
        marks = ",".join("?" * len(states))
        with self._lock:
            rows = self._db.execute(f"SELECT * FROM orders WHERE state IN ({marks}) ORDER BY id",
                                    [s.name for s in states]).fetchall()
        return [self._order(r) for r in rows]

    def accepts_per_order(self) -> dict:
        """Order id → how many times a robot accepted it (over every run)."""
        with self._lock:
            rows = self._db.execute("SELECT o.id, COUNT(e.seq) FROM orders o LEFT JOIN events e "
                                    "ON e.order_id = o.id AND e.event = 'accept' GROUP BY o.id").fetchall()
        return {r[0]: r[1] for r in rows}

    def transition(self, oid: int, event: str, text: str = "", robot: str | None = None,
                   sim_time: float | None = None) -> GoalState:
        """Apply ``event`` to order ``oid`` (:func:`~course_pkg.restaurant.actions.next_state`;
        ValueError if illegal, nothing written) and commit it with its event record."""
        with self._lock, self._tx():
            return self._transition(oid, event, text, robot, sim_time)

    def _transition(self, oid, event, text, robot, sim_time=None) -> GoalState:
        row = self._db.execute("SELECT state FROM orders WHERE id = ?", (oid,)).fetchone()
        if row is None:
            raise ValueError(f"unknown order id {oid}")
        new = next_state(row["state"], event)
        self._db.execute("UPDATE orders SET state = ?, robot = COALESCE(?, robot), "
                         "reason = CASE WHEN ? != '' THEN ? ELSE reason END WHERE id = ?",
                         (new.name, robot, text, text, oid))
        self._db.execute("INSERT INTO events (order_id, run, event, state, text, sim_time, wall) "
                         "VALUES (?, ?, ?, ?, ?, ?, ?)", (oid, self.run, event, new.name, text, sim_time, time.time()))
        return new

    @staticmethod
    def _order(row) -> dict:
        state = GoalState[row["state"]]
        result = {"state": state.name, "text": row["reason"]} if state.terminal else None
        return {"id": row["id"], "key": row["key"], "kind": row["kind"], "table": json.loads(row["target"]),
                "state": state.name, "robot": row["robot"], "reason": row["reason"], "result": result}


# --------------------------------------------------------------------------- the dispatcher

def _event_fields(ev) -> tuple:
    """(goal_id, event, feedback dict or None, reason) from a simulation event (a 4-tuple, or an
    object with those attributes)."""
    if isinstance(ev, tuple):
        goal_id, event, feedback, reason = (tuple(ev) + (None, None))[:4]
    else:
        goal_id, event = ev.goal_id, ev.event
        feedback, reason = getattr(ev, "feedback", None), getattr(ev, "reason", "")
    if feedback is not None and not isinstance(feedback, dict):
        feedback = {k: getattr(feedback, k) for k in ("robot", "pose", "distance_left")}
    return str(goal_id), event, feedback, reason or ""


class Dispatcher:
    """Owns the step-wise simulation ``service``; a daemon thread (see the module docstring)."""

    def __init__(self, store: Store, service, speed: float = DEFAULT_SPEED, dt: float = SIM_DT):
        self.store, self.service = store, service
        self.speed, self.dt = positive("speed", speed), positive("dt", dt)
        self.feedback: dict[int, dict] = {}
        self._submitted: set[int] = set()       # given to the simulation (in this run)
        self._running: set[int] = set()         # accepted by a robot, not finished
        self._cancels: list[int] = []
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="boss-dispatcher", daemon=True)
        self.error: BaseException | None = None

    def start(self):
        self._thread.start()

    def stop(self):
        self._stop.set()
        self._thread.join(timeout=10)

    @property
    def sim_time(self) -> float:
        return float(self.service.time)

    def request_cancel(self, oid: int) -> None:
        with self._lock:
            self._cancels.append(oid)

    def _run(self):
        try:
            t0 = time.monotonic()
            while not self._stop.is_set():
                self._dispatch()
                target = self.speed * (time.monotonic() - t0)
                budget = time.monotonic() + 0.05          # then let the HTTP side have the interpreter
                while self.service.time < target and time.monotonic() < budget:
                    self._handle(self.service.step(self.dt))
                    self._dispatch()
                self._poll_feedback()
                self._stop.wait(0.005)
        except BaseException as exc:   # kept for /health: a dead dispatcher must be visible
            self.error = exc
            raise

    def _dispatch(self):
        with self._lock:
            cancels, self._cancels = self._cancels, []
        for oid in cancels:
            if oid in self._submitted and self.service.cancel(str(oid)):
                continue                              # its "cancel" event (or a finish) follows
            order = self.store.get(oid)
            if order is not None and order["state"] == GoalState.RECALLING.name:
                # no robot has it (never submitted, or the simulation no longer holds it): recall it here
                self._apply(oid, "cancel", "cancelled by the client before a robot took it")
                self._submitted.discard(oid)
        for order in self.store.with_state(GoalState.PENDING):
            oid = order["id"]
            if oid in self._submitted:
                continue
            point = order["table"] if isinstance(order["table"], str) else tuple(order["table"])
            try:
                self.service.submit(str(oid), KINDS[order["kind"]], point)
            except ValueError as exc:
                self._apply(oid, "reject", str(exc))
                continue
            self._submitted.add(oid)

    def _poll_feedback(self):
        """The latest feedback of every running goal, from the simulation's ``feedback(goal_id)``
        when it has one (actionlib's feedback topic; events carry it only at transitions)."""
        poll = getattr(self.service, "feedback", None)
        if not callable(poll):
            return
        for oid in list(self._running):
            fb = poll(str(oid))
            if fb is not None:
                self._keep_feedback(oid, fb)

    def _keep_feedback(self, oid, fb):
        # through actions.Feedback: a pose that is not [x, y, θ] or a negative distance is refused
        # (said on stderr; the service goes on with the last good feedback)
        try:
            self.feedback[oid] = Feedback(str(fb["robot"]), fb["pose"], fb["distance_left"]).as_dict()
        except (ValueError, KeyError, TypeError) as exc:
            print(f"boss: order {oid}: bad feedback from the simulation: {exc!r}", file=sys.stderr)

    def _handle(self, events):
        for ev in events:
            goal_id, event, feedback, reason = _event_fields(ev)
            oid = int(goal_id)
            if feedback is not None:
                self._keep_feedback(oid, feedback)
            if event in EVENTS:
                robot = feedback["robot"] if feedback is not None else None
                new = self._apply(oid, event, reason, robot)
                if new in (GoalState.ACTIVE, GoalState.PREEMPTING):
                    self._running.add(oid)
                elif new is not None and new.terminal:
                    self.feedback.pop(oid, None)
                    self._running.discard(oid)

    def _apply(self, oid, event, text="", robot=None) -> GoalState | None:
        try:
            return self.store.transition(oid, event, text, robot, sim_time=float(self.service.time))
        except ValueError as exc:
            # the simulation reported an event the protocol forbids: say so, never stop the service
            print(f"boss: order {oid}: {exc}", file=sys.stderr)
            return None


# --------------------------------------------------------------------------- the app

def default_service(localize: bool = True):
    """The chapter's step-wise simulation of the three robots (``simulation.Service``);
    ``localize``: each robot plans from its own AMCL estimate (else from its true pose)."""
    from course_pkg.restaurant.simulation import Service

    return Service(localize=localize)


def create_app(db, simulate: bool = False, *, speed: float = DEFAULT_SPEED, service_factory=None):
    """The FastAPI app of the Boss node on the SQLite file ``db``. ``simulate``: serve the orders
    with ``service_factory()`` (default :func:`default_service`), ``speed`` × real time."""
    speed = positive("speed", speed)
    db = Path(db)
    check_table = _floor_checker()
    state = {}

    @asynccontextmanager
    async def lifespan(app):
        store = Store(db)
        state["store"] = store
        if simulate:
            d = Dispatcher(store, (service_factory or default_service)(), speed)
            state["dispatcher"] = d
            d.start()
        yield
        if "dispatcher" in state:
            state["dispatcher"].stop()
        store.close()

    app = FastAPI(title="Boss node", lifespan=lifespan)

    def error(status, reason):
        return JSONResponse({"detail": reason}, status_code=status)

    def view(order):
        d = state.get("dispatcher")
        fb = d.feedback.get(order["id"]) if d is not None else None
        return order | {"feedback": fb}

    @app.post("/orders")
    async def post_order(request: Request):
        length = request.headers.get("content-length")
        if length is not None and length.isdigit() and int(length) > MAX_BODY:
            return error(413, f"body of {int(length)} bytes is over the {MAX_BODY}-byte limit")
        body = bytearray()
        async for chunk in request.stream():
            body += chunk
            if len(body) > MAX_BODY:
                return error(413, f"body is over the {MAX_BODY}-byte limit")
        try:
            data = json.loads(bytes(body))
        except (ValueError, UnicodeDecodeError):
            return error(400, "body is not JSON")
        if not isinstance(data, dict):
            return error(422, f"body must be a JSON object, got {type(data).__name__}")
        missing = [k for k in ("kind", "table", "key") if k not in data]
        if missing:
            return error(422, f"body lacks {', '.join(missing)}")
        extra = sorted(set(data) - {"kind", "table", "key"})
        if extra:
            return error(422, f"unknown field(s) {', '.join(extra)}")
        kind, table, key = data["kind"], data["table"], data["key"]
        if not isinstance(key, str) or not key or len(key) > MAX_KEY:
            return error(422, f"key must be a non-empty string of at most {MAX_KEY} characters, got {key!r:.60}")
        if kind not in KINDS:
            return error(422, f"unknown kind {kind!r:.60}; kinds: {', '.join(KINDS)}")
        _, reason = check_table(table)
        if reason:
            return error(422, reason)
        try:
            order, created = await run_in_threadpool(state["store"].create, key, kind, table)
        except ValueError as exc:
            return error(409, str(exc))
        return JSONResponse({"id": order["id"], "state": order["state"]}, status_code=201 if created else 200)

    @app.get("/orders")
    async def list_orders():
        orders = await run_in_threadpool(state["store"].all)
        return {"orders": [view(o) for o in orders]}

    @app.get("/orders/{oid}")
    async def get_order(oid: int):
        order = await run_in_threadpool(state["store"].get, oid)
        if order is None:
            return error(404, f"no order {oid}")
        return view(order)

    @app.post("/orders/{oid}/cancel")
    async def cancel_order(oid: int):
        store = state["store"]
        order = await run_in_threadpool(store.get, oid)
        if order is None:
            return error(404, f"no order {oid}")
        s = GoalState[order["state"]]
        if s.terminal:
            return error(409, f"order {oid} is already finished ({s.name})")
        if s in (GoalState.PENDING, GoalState.ACTIVE):
            d = state.get("dispatcher")
            now = d.sim_time if d is not None else None
            try:
                s = await run_in_threadpool(store.transition, oid, "cancel_request", "cancel requested by the client",
                                            None, now)
            except ValueError:               # it finished meanwhile
                order = await run_in_threadpool(store.get, oid)
                return error(409, f"order {oid} is already finished ({order['state']})")
            if d is not None:
                d.request_cancel(oid)
            elif s is GoalState.RECALLING:    # no robots: nobody else will ever recall it
                s = await run_in_threadpool(store.transition, oid, "cancel", "cancelled by the client")
        return JSONResponse({"id": oid, "state": s.name}, status_code=202)

    @app.get("/health")
    async def health():
        d = state.get("dispatcher")
        out = {"status": "ok", "simulate": simulate, "run": state["store"].run}
        if d is not None:
            out["sim_time"] = d.sim_time
            if d.error is not None:
                return JSONResponse(out | {"status": "error", "detail": repr(d.error)}, status_code=500)
        return out

    return app


def serve(port: int, db, simulate: bool = False, speed: float = DEFAULT_SPEED, localize: bool = True) -> None:
    """Serve the Boss node on http://127.0.0.1:``port`` (0: a free port) until stopped; prints
    ``boss node listening on http://127.0.0.1:PORT`` once the socket is bound. ``simulate``,
    ``speed``: see :func:`create_app`; ``localize``: see :func:`default_service`."""
    import uvicorn

    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise ValueError(f"port must be an integer in 0-65535, got {port!r}")
    app = create_app(db, simulate, speed=speed, service_factory=lambda: default_service(localize))
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    sock.bind(("127.0.0.1", port))
    print(f"boss node listening on http://127.0.0.1:{sock.getsockname()[1]}", flush=True)
    server = uvicorn.Server(uvicorn.Config(app, log_level="warning", access_log=False))
    server.run(sockets=[sock])


# --------------------------------------------------------------------------- a server in a subprocess

#: The six orders of section V (Table IV), as the end devices post them: (kind, table).
SECTION_V_ORDERS = [("reception", "table 1"), ("reception", "table 2"), ("meal", "table 3"), ("meal", "table 2"),
                    ("plate", "table 3"), ("plate", "table 1")]


class ServerProcess:
    """``python -m course_pkg restaurant serve --port 0 --db DB [--simulate --speed X]`` in a
    subprocess, on a free port of 127.0.0.1; ``url`` once ``GET /health`` answers 200.
    ``kill()`` sends SIGKILL (no shutdown of any kind), ``stop()`` SIGTERM (uvicorn's graceful
    shutdown). A context manager: leaving it stops the server if it still runs."""

    def __init__(self, db, *, simulate: bool = False, speed: float = DEFAULT_SPEED, localize: bool = True,
                 timeout: float = 60.0):
        import httpx

        from course_pkg.paths import repo_root

        cmd = [sys.executable, "-m", "course_pkg", "restaurant", "serve", "--port", "0", "--db", str(db)]
        if simulate:
            cmd += ["--simulate", "--speed", repr(float(positive("speed", speed)))]
            if not localize:
                cmd.append("--no-localize")
        self._stderr = tempfile.TemporaryFile()
        self.proc = subprocess.Popen(cmd, cwd=repo_root(), stdout=subprocess.PIPE, stderr=self._stderr, text=True)
        line = self.proc.stdout.readline()
        if not line.startswith("boss node listening on "):
            self.proc.kill()
            self.proc.wait()
            raise RuntimeError(f"the Boss node did not start: {self._stderr_text()}")
        self.url = line.split()[-1]
        deadline = time.monotonic() + timeout
        while True:
            try:
                if httpx.get(self.url + "/health", timeout=5).status_code == 200:
                    break
            except httpx.TransportError:
                pass
            if self.proc.poll() is not None or time.monotonic() > deadline:
                self.kill()
                raise RuntimeError(f"the Boss node did not answer /health: {self._stderr_text()}")
            time.sleep(0.05)

    def _stderr_text(self) -> str:
        self._stderr.seek(0)
        return self._stderr.read().decode(errors="replace")[-2000:]

    @property
    def pid(self) -> int:
        return self.proc.pid

    def kill(self) -> None:
        """SIGKILL: the process dies at once, nothing is flushed or closed."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGKILL)
        self.proc.wait(30)

    def stop(self) -> int:
        """SIGTERM, then wait for the graceful shutdown; the exit code."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(30)
            except Exception:
                self.proc.kill()
                self.proc.wait()
        return self.proc.returncode

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()
        self._stderr.close()
        return False


def _wait_until(client, done, timeout: float, poll: float = 0.1) -> list[dict]:
    """Poll ``GET /orders`` until ``done(orders)`` or ``timeout`` (s); the last orders."""
    deadline = time.monotonic() + timeout
    while True:
        orders = client.get("/orders").json()["orders"]
        if done(orders) or time.monotonic() > deadline:
            return orders
        time.sleep(poll)


def count_lost_and_twice(accepted: dict, retries: dict, final: list, history: dict) -> dict:
    """What :func:`kill_restart_run` counts, from what the client saw.

    ``accepted`` key → id answered before the kill; ``retries`` key → (status, id) of the same POST
    after the restart; ``final`` the orders of ``GET /orders`` at the end; ``history`` id → its
    events (``GET /orders/{id}``'s ``history``). Returns ``lost`` (accepted keys missing at the end,
    or under another id), ``duplicates`` (accepted keys the retry gave a new id), ``served_twice``
    (orders with more than one "accept" event, plus ``duplicates``)."""
    by_key = {o["key"]: o for o in final}
    lost = sum(1 for key, oid in accepted.items() if key not in by_key or by_key[key]["id"] != oid)
    duplicates = sum(1 for key, (_, oid) in retries.items() if key in accepted and oid != accepted[key])
    accepted_twice = sum(1 for h in history.values() if sum(e["event"] == "accept" for e in h) > 1)
    return {"lost": lost, "served_twice": accepted_twice + duplicates, "duplicates": duplicates}


def kill_restart_run(orders=None, *, speed: float = 100.0, localize: bool = True, timeout: float = 300.0) -> dict:
    """The Boss node with --simulate, killed (SIGKILL) in the middle of the service and started
    again on the same SQLite file; counts the orders lost and served twice.

    ``orders``: (kind, table) pairs (default :data:`SECTION_V_ORDERS`), posted with keys
    ``device-0`` …; ``localize`` as for :func:`default_service`; the server is killed once at least one order has SUCCEEDED while another is
    ACTIVE. After the restart every device posts its order again with the same key (it never saw
    the answer, say) and the service runs until every order is finished, or ``timeout`` (s, wall).

    Returns ``accepted`` (orders whose POST was answered 201/200 before the kill), ``lost`` (of
    those, the ones missing after the restart, or under another id), ``served_twice`` (orders a
    robot accepted more than once, over both runs, plus keys that the retry turned into a second
    order), ``duplicates`` (that second term alone), ``aborted_at_restart`` (ACTIVE at the kill,
    ABORTED by the recovery rule), ``succeeded``, ``unfinished`` (not terminal at the end: the
    count is then incomplete), ``states_at_kill`` (read from the SQLite file after the kill) and
    ``final_states`` (state → count), and ``sim_time_at_kill`` (s, just before the kill).
    """
    import httpx

    orders = list(SECTION_V_ORDERS if orders is None else orders)
    if not orders:
        raise ValueError("orders must hold at least one (kind, table) pair")
    timeout = positive("timeout", timeout)
    with tempfile.TemporaryDirectory() as tmp:
        db = Path(tmp) / "orders.db"
        accepted = {}
        with ServerProcess(db, simulate=True, speed=speed, localize=localize) as server, \
                httpx.Client(base_url=server.url, timeout=30) as c:
            for k, (kind, table) in enumerate(orders):
                r = c.post("/orders", json={"kind": kind, "table": table, "key": f"device-{k}"})
                if r.status_code in (200, 201):
                    accepted[f"device-{k}"] = r.json()["id"]

            def mid_service(os_):
                states = {o["state"] for o in os_}
                return "SUCCEEDED" in states and "ACTIVE" in states

            _wait_until(c, mid_service, timeout)
            sim_time_at_kill = c.get("/health").json().get("sim_time", float("nan"))
            server.kill()
        # what the file holds after the kill: the states the restart starts from
        with sqlite3.connect(db) as con:
            at_kill = [{"state": row[0]} for row in con.execute("SELECT state FROM orders")]
        con.close()
        with ServerProcess(db, simulate=True, speed=speed, localize=localize) as server, \
                httpx.Client(base_url=server.url, timeout=30) as c:
            retries = {}
            for k, (kind, table) in enumerate(orders):
                r = c.post("/orders", json={"kind": kind, "table": table, "key": f"device-{k}"})
                retries[f"device-{k}"] = (r.status_code, r.json().get("id"))
            final = _wait_until(c, lambda os_: all(GoalState[o["state"]].terminal for o in os_), timeout)
            history = {o["id"]: c.get(f"/orders/{o['id']}").json()["history"] for o in final}
    counts = count_lost_and_twice(accepted, retries, final, history)
    return {
        "accepted": len(accepted),
        **counts,
        "aborted_at_restart": sum(1 for o in final if o["reason"] == RESTART_REASON),
        "succeeded": sum(1 for o in final if o["state"] == "SUCCEEDED"),
        "unfinished": sum(1 for o in final if not GoalState[o["state"]].terminal),
        "states_at_kill": dict(Counter(o["state"] for o in at_kill)),
        "final_states": dict(Counter(o["state"] for o in final)),
        "sim_time_at_kill": float(sim_time_at_kill),
    }
