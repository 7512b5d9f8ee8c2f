"""Chapter ``restaurant``: Lin, Tsai & Tai, "Task Allocation and Food Servicing of a Collaborative
Multi-Robot System for IoT-based Intelligent Restaurant" — three service robots, a Boss node.

Modules, in the paper's order: :mod:`~course_pkg.restaurant.world` (the floor, the eight circle
points and their adjacency, eq. 1 — reconstructed: the paper's floor plan is in a missing figure),
:mod:`~course_pkg.restaurant.map_server` (the floor as a ROS map_server map, its likelihood field
and the grid planner), :mod:`~course_pkg.restaurant.kld` (section III, Table I: KLD-sampling Monte
Carlo localization) and :mod:`~course_pkg.restaurant.global_localization` (a robot localised from
nothing), :mod:`~course_pkg.restaurant.graph` (section IV.1, Table II: Dijkstra),
:mod:`~course_pkg.restaurant.path` (the path geometry) and :mod:`~course_pkg.restaurant.dwa` (Table III:
the dynamic window approach), :mod:`~course_pkg.restaurant.allocation` (section IV.2, Fig. 7: the
market-based allocation), :mod:`~course_pkg.restaurant.simulation` (section V, Table IV: the service
in pymunk, every robot on its own AMCL), :mod:`~course_pkg.restaurant.actions` and
:mod:`~course_pkg.restaurant.boss` (the action protocol and the Boss node as an HTTP service),
:mod:`~course_pkg.restaurant.plots`, and ``reproduce``, ``bench``, ``exercises``.
"""
