"""The laser range finder: a fan of pymunk ray casts from the robot, through the robot's own shape.

The paper does not give its scanner's data sheet; ours is modelled on a Hokuyo UTM-30LX (270° field
of view, 0.1-30 m, repeatability σ < 10 mm), decimated to 1° steps and capped at the 10 m span its
accuracy is specified for (``models/localization_robot.json``, key ``lidar``). A beam that hits
nothing within ``max_range`` reads exactly ``max_range``; every other reading gets Gaussian noise
of standard deviation δr (the δ_r of eq. 4).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pymunk

from course_pkg.localization.world import load_params
from course_pkg.planar import cast_rays
from course_pkg.validation import as_float_array, non_negative, positive, positive_int


@dataclass(frozen=True)
class LaserScanner:
    """Data sheet of the simulated scanner: ``beams`` over ``fov`` (rad) centred on the robot's
    heading, ranges in [``min_range``, ``max_range``] (m), noise std ``range_noise_std`` = δr (m)."""

    beams: int = 271
    fov: float = np.radians(270.0)
    min_range: float = 0.1
    max_range: float = 10.0
    range_noise_std: float = 0.01
    scan_rate_hz: float = 10.0

    def __post_init__(self):
        positive_int("beams", self.beams)
        if self.beams < 2:
            raise ValueError(f"beams must be at least 2, got {self.beams}")
        positive("fov", self.fov)
        if self.fov > 2 * np.pi:
            raise ValueError(f"fov must be at most 2π, got {self.fov}")
        positive("min_range", self.min_range)
        if positive("max_range", self.max_range) <= self.min_range:
            raise ValueError(f"max_range must exceed min_range, got {self.max_range} <= {self.min_range}")
        non_negative("range_noise_std", self.range_noise_std)
        positive("scan_rate_hz", self.scan_rate_hz)

    @classmethod
    def from_model(cls, name: str = "localization_robot.json") -> "LaserScanner":
        d = load_params(name)["lidar"]
        return cls(beams=d["beams"], fov=np.radians(d["fov_deg"]), min_range=d["min_range"],
                   max_range=d["max_range"], range_noise_std=d["range_noise_std"],
                   scan_rate_hz=d["scan_rate_hz"])

    @property
    def angles(self) -> np.ndarray:
        """Beam angles in the robot frame (rad), shape (beams,), from -fov/2 to +fov/2."""
        return np.linspace(-self.fov / 2, self.fov / 2, self.beams)

    @property
    def angle_step(self) -> float:
        """Δα of eqs. (3)-(4): the angle between neighbouring beams (rad)."""
        return self.fov / (self.beams - 1)

    def scan(self, space: pymunk.Space, pose, rng: np.random.Generator | None = None) -> np.ndarray:
        """Ranges (m, shape (beams,)) seen from ``pose`` [x, y, θ] by ray casts against ``space``.

        Rays ignore every shape in the robot's collision group (its own body). A ray that hits
        nothing reads ``max_range`` (no noise); ``rng`` adds N(0, δr²) noise to the hits (``None``:
        noise-free), clipped to [min_range, max_range).
        """
        x, y, th = as_float_array("pose", pose, (3,))
        out = cast_rays(space, (x, y), self.angles + th, self.max_range)
        hit = out < self.max_range
        if rng is not None and self.range_noise_std > 0:
            out[hit] += self.range_noise_std * rng.standard_normal(int(hit.sum()))
            out[hit] = np.clip(out[hit], self.min_range, np.nextafter(self.max_range, 0))
        return out
