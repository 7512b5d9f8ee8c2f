"""Chapter ``impedance``: Chen, Cheng, Wu, *Observer-based Impedance Control for Power Assisting
Devices* (paper 1).

One module per section of the paper:

* :mod:`~course_pkg.impedance.dynamics` -- §II-A: M(θ), H(θ, θ̇), G(θ), B(θ̇), kinematics (errata fixed),
  and the barycentric parameters φ (eq. 3) with the physical parameters they come from;
* :mod:`~course_pkg.impedance.device` -- the simulated device: URDF built from φ, the DART plant;
* :mod:`~course_pkg.impedance.sensing` -- §VI-A: quantised encoders behind gearboxes, finite differences;
* :mod:`~course_pkg.impedance.identification` -- §II-B, eqs. 3-5 and 17: regressor Λ, least squares;
* :mod:`~course_pkg.impedance.computed_torque` -- §III-A, eq. 6;
* :mod:`~course_pkg.impedance.observer` -- §IV, eqs. 7, 8, 10-12: direct and integration-by-parts observers;
* :mod:`~course_pkg.impedance.contact_force` -- §IV, eq. 9, including θ2 = 0;
* :mod:`~course_pkg.impedance.impedance_control` -- §V-D, eqs. 13-16;
* :mod:`~course_pkg.impedance.load_design` -- §V-A..C: mass, spring, damper and rehabilitation rules;
* :mod:`~course_pkg.impedance.user` -- the simulated user (intent, force limit, Hill-type line);
* :mod:`~course_pkg.impedance.simulator` -- the closed loop at 1 kHz with the DART plant;
* :mod:`~course_pkg.impedance.scenarios` -- §VI: identification, Tables II-III, the four exercises;
* :mod:`~course_pkg.impedance.view` -- the meshcat 3D view of the device, with the force arrow;
* :mod:`~course_pkg.impedance.reproduce`, :mod:`~course_pkg.impedance.bench`,
  :mod:`~course_pkg.impedance.exercises` -- the CLI's rows and the exercise checks.
"""
