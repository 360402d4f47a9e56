"""ROS-free geometry and sensor models shared by the simulator and US_VIR (numpy, shapely,
numba for the hot loops).

Modules:
    :mod:`~hilare.models.geometry`: :class:`Pose2D`, angle wrapping, point transforms.
    :mod:`~hilare.models.world`: obstacles from YAML (known/smooth flags, constant velocity),
        :class:`SegmentSet` arrays, shapely shapes and spatial index.
    :mod:`~hilare.models.robot`: robot profiles (footprint, wheels, limits, laser, 32-sonar
        ring) loaded from ``profiles/*.yaml``.
    :mod:`~hilare.models.kinematics`: differential drive with acceleration and speed
        saturation, midpoint integration, odometry with radius and axle errors.
    :mod:`~hilare.models.raycast`: ray casting against segment sets (the numpy reference
        and the compiled path of :mod:`~hilare.models.range_kernels`, numba).
    :mod:`~hilare.models.sensors`: the laser scanner and the sonar ring (cone, specular loss,
        noise, rebound, Select/Simult).
    :mod:`~hilare.models.collision`: footprint at a pose, clearance, collision test.
    :mod:`~hilare.models.segmentation`, :mod:`~hilare.models.bitmap`: range segmentation and
        the rasterised world of US_VIR.

Shipped data: ``worlds/*.yaml`` (``empty_room``, ``lab``) and ``profiles/*.yaml``
(``hilare2``, ``hilare2_trailer2003``, ``hilare2_drift``). No module here imports rclpy.
"""
