"""The simulated Hilare2: a deterministic stepper (:mod:`hilare_sim.core`, no ROS) and the
node that publishes ``/clock``, ``/scan``, ``/sonar``, ``/odom`` and ``/sim/truth`` and obeys
``/cmd_vel`` (:mod:`hilare_sim.node`). Worlds and robot profiles come from
:mod:`hilare.models`."""
