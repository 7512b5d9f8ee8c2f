"""Chapter ``restaurant``: Lin, Tsai & Tai, "Task Allocation and Food Servicing of a Collaborative
Multi-Robot System for IoT-based Intelligent Restaurant" — three service robots, a Boss node.

Modules, in the paper's order: :mod:`~course_pkg.restaurant.world` (the floor, the eight circle
points and their adjacency, eq. 1 — reconstructed: the paper's floor plan is in a missing figure),
:mod:`~course_pkg.restaurant.kld` (section III, Table I: KLD-sampling Monte Carlo localization),
:mod:`~course_pkg.restaurant.graph` (section IV.1, Table II: Dijkstra), :mod:`~course_pkg.restaurant.dwa`
(Table III: the dynamic window approach), :mod:`~course_pkg.restaurant.allocation` (section IV.2,
Fig. 7: the market-based allocation), :mod:`~course_pkg.restaurant.simulation` (section V, Table IV:
the six-task service in pymunk), :mod:`~course_pkg.restaurant.plots`, and ``reproduce``, ``bench``,
``exercises``.
"""
