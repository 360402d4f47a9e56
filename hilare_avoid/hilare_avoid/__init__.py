"""Avoid: the rotational potential field, RtCam and RtPtCam ([K] Khatib 1996, ch. 1-2).

A reader looking for "the rotational potential" finds it in :mod:`potentials`; every module
except ``node`` is pure numpy (and shapely in the tests), without ROS:

* :mod:`params` — :class:`~params.AvoidParams`, every tunable with the digest §8 defaults, the
  derived ``R_h``, ``k1_for(d0)`` (eq. 1.17 inverse), ``d0i(limits)`` and ``d0c(s)`` (§2.3.3).
* :mod:`obstacles` — :class:`~obstacles.ObstacleSet` (segments and points in ``base_link``,
  known flags, non-finite rows counted and dropped) and the exact body distances of the
  rectangular footprint (:func:`~obstacles.body_distances`).
* :mod:`potentials` — eq. 1.15-1.21: the robot-to-segment angle φ, ``p1``/``p2``, the rotational
  force and torque (and the classical φ² ≡ 1 baseline), point forces, the hyperbolic attraction.
* :mod:`command` — force → (v, ω) at the control point with the κ_τ torque term (§1.7.5 and
  Annex C.3), the braking cap and the rotation-aware safety filter, the saturation.
* :mod:`well` — the potential-well detector (eq. 1.22, 1.23).
* :mod:`matching` — real/virtual segment matching (§2.3.2, Fig. 2.9) and classification.
* :mod:`rtcam` — :class:`~rtcam.RtCam` (``avoidGoto``) and the shared :class:`~rtcam.ForceField`.
* :mod:`rtptcam` — :class:`~rtptcam.RtPtCam` (``avoidTrack``): the memorised set-point window
  and the NOMINAL / AVOIDANCE / SMOOTHING machine (§2.2.3).
* :mod:`oracle` and :mod:`scenarios` — a closed-loop harness with oracle perception, pilot
  stand-ins, and the digest §5 experiments (used by the tests and ``scripts/avoid_compare.py``).
* ``node`` — the ROS 2 Avoid module wiring these to posters and requests.
"""
