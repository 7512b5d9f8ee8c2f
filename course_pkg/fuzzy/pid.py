"""Section III.B: the PID controller the paper compares against, G_c(s) = K_P + K_D s + K_I / s (6).

Discretised at the control period T (backward differences, rectangle-rule integral):

    u_k = −(K_P e_k + K_I T Σ_{m≤k} e_m + K_D (e_k − e_{k−1}) / T),

(or K_D times a measured rate, when one is given),

with e the displacement error (position minus reference, as the fuzzy controller uses it, hence
the minus sign) and u the motor voltage, clipped to ±``limit``. ``anti_windup`` stops integrating
while the output is saturated in the direction the error pushes (conditional integration); the
paper's PID has none. The section's transfer-function view (a lead-lag compensator with a pole at
the origin) is :func:`pid_transfer_function`, in python-control.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from course_pkg.validation import as_float, non_negative, positive

#: The paper's "fine-tuned" gains (section IV), units not given.
PAPER_GAINS = {"kp": 5.0, "ki": 250.0, "kd": 5.0}


@dataclass
class PID:
    """Discrete PID on the displacement error; gains in V/m, V/(m s), V s/m; ``period`` T (s)."""

    kind = "pid"

    kp: float
    ki: float
    kd: float
    period: float = 0.1
    limit: float = 12.0
    anti_windup: bool = False

    def __post_init__(self):
        for name in ("kp", "ki", "kd"):
            non_negative(name, getattr(self, name))
        positive("period", self.period)
        positive("limit", self.limit)
        self.reset()

    def reset(self):
        self.integral = 0.0
        self.previous = None

    def __call__(self, e: float, de: float | None = None) -> float:
        """Voltage (V) for displacement error ``e`` (m) at this sample; ``de`` (m/s) its rate if
        measured (the chapter's runs take it from the encoders), else the backward difference."""
        e = as_float("e", e)
        if de is not None:
            de = as_float("de", de)
        elif self.previous is None:
            de = 0.0
        else:
            de = (e - self.previous) / self.period
        self.previous = e
        trial = self.integral + e * self.period
        u = -(self.kp * e + self.ki * trial + self.kd * de)
        # anti-windup: while saturated, hold the integral if this error would drive it further
        # into saturation (u gains −K_I e T from it); let it unwind otherwise
        winding = abs(u) > self.limit and np.sign(-e) == np.sign(u)
        if not (self.anti_windup and winding):
            self.integral = trial
        return float(np.clip(u, -self.limit, self.limit))


def pid_transfer_function(kp: float, ki: float, kd: float):
    """G_c(s) = K_P + K_D s + K_I / s = (K_D s² + K_P s + K_I) / s, a ``control.TransferFunction``
    (improper when K_D > 0: a PD part has no finite high-frequency gain)."""
    import control

    for name, v in (("kp", kp), ("ki", ki), ("kd", kd)):
        non_negative(name, v)
    return control.tf([kd, kp, ki], [1.0, 0.0])
