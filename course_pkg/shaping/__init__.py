"""Chapter ``shaping``: vibration suppression of a 6-DOF elastic-joint arm by multi-mode robust
input shaping (paper 5). One module per section of the paper:

* :mod:`course_pkg.shaping.model`      -- II.A elastic-joint dynamics (eqs. 1-3), the Table II arm
* :mod:`course_pkg.shaping.trajectory` -- the 9th-order rest-to-rest trajectories (q and 4 derivatives)
* :mod:`course_pkg.shaping.control`    -- II.B feedforward (eqs. 4, 6, corrected) and motor-side PD (eq. 7)
* :mod:`course_pkg.shaping.modal`      -- II.C PolyMAX / LSCF modal estimation (eqs. 8-16)
* :mod:`course_pkg.shaping.shapers`    -- III.A-B ZV, ZVD, EI, FMIS-ZV, robust and multi-mode shapers
* :mod:`course_pkg.shaping.ace`        -- III.B accelerator (eqs. 24-25), contour-error compensation (29-31)
* :mod:`course_pkg.shaping.simulation` -- IV-V the architecture of Fig. 5 run on the simulated arm
"""

from course_pkg.shaping.shapers import (convolve_shapers, derivative_constraints, ei_shaper, fmis_zv_shaper, multimode_shaper,
                                        poles_to_modal, residual_vibration, robust_shaper, shape,
                                        shaped_derivatives, shaper_delay, zv_shaper, zvd_shaper)

__all__ = ["zv_shaper", "zvd_shaper", "ei_shaper", "fmis_zv_shaper", "robust_shaper", "convolve_shapers",
           "multimode_shaper", "residual_vibration", "derivative_constraints", "shape", "shaped_derivatives", "shaper_delay",
           "poles_to_modal"]
