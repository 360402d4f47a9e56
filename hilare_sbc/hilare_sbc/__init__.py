"""SBC: sensor-based actions with task potentials, and plans of them (thesis Part II, ch. 3-4).

Pure core (numpy and shapely through :mod:`hilare.models`; no rclpy); the ROS node wraps it.

Modules:
    :mod:`~hilare_sbc.potentials`: the primitive potentials and switching functions
        (eq. 3.1-3.4, §3.6 switch potentials, eq. 1.16-1.18 rotational repulsion).
    :mod:`~hilare_sbc.control`: force at the control point → (v, ω) with the robot's
        saturations, braking profiles, the local-minimum monitor.
    :mod:`~hilare_sbc.body`: :class:`~hilare_sbc.body.RobotModel` and body-to-obstacle
        distances, task sectors.
    :mod:`~hilare_sbc.observation`: what a step reads (pose, sonar echoes, segments).
    :mod:`~hilare_sbc.perception`: one step's obstacles, repulsion of the non-task objects,
        wall tracking with collinear merging across openings.
    :mod:`~hilare_sbc.vertex`: vertex detection from laser segments and sonar monitoring.
    :mod:`~hilare_sbc.servoed`: convex vertex search with servoed laser shots (annex B.3).
    Actions (each a frozen request dataclass + an executor with ``start``/``step``):
        :mod:`~hilare_sbc.free_space` (SBC_TURN, SBC_MOVE, SBC_ARC),
        :mod:`~hilare_sbc.contact` (SBC_MOVE_TO_CONTACT),
        :mod:`~hilare_sbc.parallelize` (SBC_PARALLELIZE),
        :mod:`~hilare_sbc.wall_follow` (SBC_WALL_FOLLOW with wall chaining),
        :mod:`~hilare_sbc.corridor` (SBC_FOLLOW_CORRIDOR, a proposal),
        :mod:`~hilare_sbc.maintain` (SBC_MAINTAIN_POSITION, a proposal),
        :mod:`~hilare_sbc.lose_obstacles` (SBC_LOSE_OBSTACLES, a proposal).
    :mod:`~hilare_sbc.action`: the shared life cycle (smooth stop before a failure, abort).
    :mod:`~hilare_sbc.plan`: the SBCM sequencer (start, concatenate, abandon, suspend on error).
    :mod:`~hilare_sbc.tunables`: every gain and threshold, one dataclass per action.
    :mod:`~hilare_sbc.harness`: closed-loop runs in a simulated world without ROS.

Signs and parameters the thesis text lost are resolved in ``hilare_sbc/DERIVATIONS.md``.
"""
