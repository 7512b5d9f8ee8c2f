"""Chapter ``localization``: Hsu & Yang, "A Wheeled Robot Indoor Positioning System Based on
Particle Filter" — a tri-omni robot, a laser range finder and a particle filter on a line map.

Modules, in the paper's order: :mod:`~course_pkg.localization.world` (the indoor map),
:mod:`~course_pkg.localization.robot` (section II: kinematics, eq. 1, dead reckoning),
:mod:`~course_pkg.localization.lidar` (the scanner), :mod:`~course_pkg.localization.controller`
(Fig. 2), :mod:`~course_pkg.localization.features` (section 3.2, eqs. 3-9),
:mod:`~course_pkg.localization.resampling` (section 3.3), :mod:`~course_pkg.localization.pf`
(the filter, Fig. 7), :mod:`~course_pkg.localization.simulate` (the 80 m route, section V),
:mod:`~course_pkg.localization.plots` (the figures), and ``reproduce``, ``bench``, ``exercises``.
"""

from course_pkg.localization.resampling import (METHODS, check_weights, multinomial_resample,
                                                residual_resample, rsr_resample, stratified_resample,
                                                systematic_resample)

__all__ = ["METHODS", "check_weights", "multinomial_resample", "stratified_resample", "systematic_resample",
           "residual_resample", "rsr_resample"]
