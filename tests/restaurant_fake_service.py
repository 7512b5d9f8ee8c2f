"""A stand-in for ``simulation.Service`` with the same interface, for the Boss node's tests:
three robots that glide in straight lines at 0.22 m/s (no physics), first come first served.
It lets the HTTP tests drive the dispatcher in well under a second of simulated time per metre."""

import numpy as np

from course_pkg.restaurant.world import load_restaurant

FIXED_END = {"reception": "reception", "meal delivery": "kitchen", "meal": "kitchen"}


class FakeService:
    speed = 0.22

    def __init__(self, restaurant=None, *, seed=0, localize=True):
        self.r = restaurant or load_restaurant()
        self.time = 0.0
        self.home = [np.array(p[:2], dtype=float) for p in self.r.data["robots"]["start"]]
        self.pos = [h.copy() for h in self.home]
        self.goal = [None] * 3          # (goal_id, [waypoints])
        self.queue = []
        self.submitted = []
        self._events = []

    def submit(self, goal_id, kind, point):
        if not isinstance(point, str) or point not in self.r.task_points:
            raise ValueError(f"unreachable or unknown point {point!r}")
        if kind in ("plate retrieval", "plate"):
            stops = [point, "kitchen"]
        elif kind in FIXED_END:
            stops = [FIXED_END[kind], point]
        else:
            raise ValueError(f"unknown kind {kind!r}")
        self.submitted.append(goal_id)
        self.queue.append((goal_id, [self.r.task_points[s][0] for s in stops]))

    def cancel(self, goal_id):
        for k, q in enumerate(self.queue):
            if q[0] == goal_id:
                del self.queue[k]
                self._events.append((goal_id, "cancel", None, "recalled"))
                return True
        for i, g in enumerate(self.goal):
            if g is not None and g[0] == goal_id:
                self.goal[i] = None         # stops where it is, then drives back to standby
                self._events.append((goal_id, "cancel", self._fb(i, g), "preempted"))
                return True
        return False

    def _fb(self, i, g):
        left = float(np.linalg.norm(g[1][0] - self.pos[i]) + sum(
            np.linalg.norm(b - a) for a, b in zip(g[1][:-1], g[1][1:])))
        return {"robot": f"R{i + 1}", "pose": (*self.pos[i], 0.0), "distance_left": left}

    def step(self, dt):
        events, self._events = self._events, []
        for i in range(3):
            if self.goal[i] is None and self.queue:
                self.goal[i] = self.queue.pop(0)
                events.append((self.goal[i][0], "accept", self._fb(i, self.goal[i]), ""))
            g = self.goal[i]
            target = g[1][0] if g is not None else self.home[i]
            d = target - self.pos[i]
            n = np.linalg.norm(d)
            self.pos[i] = target.copy() if n <= self.speed * dt else self.pos[i] + d / n * self.speed * dt
            if g is not None:
                if np.allclose(self.pos[i], g[1][0]):
                    g[1].pop(0)
                if not g[1]:
                    self.goal[i] = None
                    events.append((g[0], "succeed", {"robot": f"R{i + 1}", "pose": (*self.pos[i], 0.0),
                                                     "distance_left": 0.0}, ""))
                else:
                    events.append((g[0], None, self._fb(i, g), ""))
        self.time += dt
        return events
