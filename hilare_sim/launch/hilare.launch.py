"""The simulated Hilare2 and every module of the suite, each in its own process (as on the
robot), on the simulator's ``/clock``:

    ros2 launch hilare_sim hilare.launch.py world:=mission_lab start_x:=1.0 start_y:=1.0

Each module reads its installed ``config/<module>.yaml``; ``profile`` and ``use_sim_time``
are set for all, US_VIR's map is the world's known obstacles. ``viz:=false`` leaves out the
marker node. Requests then go through ``ros2 action send_goal`` / ``ros2 service call`` (see
the README's node table), or ``hilare mission --processes`` runs the default mission this way.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

MODULES = (
    ("hilare", "loco"), ("hilare", "us"), ("hilare", "laser"), ("hilare", "us_vir"),
    ("hilare", "pilo"), ("hilare_avoid", "avoid"), ("hilare_sbc", "sbc"),
    ("hilare_band", "band"),
)
"""(package, executable) of every module; the node name is the executable's."""

ARGUMENTS = (
    ("world", "mission_lab", "a shipped world (hilare/models/worlds) or a YAML path"),
    ("profile", "hilare2", "a shipped robot profile or a YAML path"),
    ("start_x", "1.0", "start pose [m]"),
    ("start_y", "1.0", "start pose [m]"),
    ("start_theta", "0.0", "start heading [rad]"),
    ("mode", "realtime", "simulator mode: realtime or fast"),
    ("viz", "true", "start the marker node (/viz/world, /viz/robot)"),
)


def _config(package: str, name: str) -> PathJoinSubstitution:
    return PathJoinSubstitution([FindPackageShare(package), "config", f"{name}.yaml"])


def generate_launch_description() -> LaunchDescription:
    arg = {name: LaunchConfiguration(name) for name, _, _ in ARGUMENTS}
    actions: list = [DeclareLaunchArgument(name, default_value=default, description=text)
                     for name, default, text in ARGUMENTS]
    actions.append(Node(
        package="hilare_sim", executable="sim", output="screen",
        parameters=[_config("hilare_sim", "hilare_sim"), {
            "world": arg["world"], "profile": arg["profile"], "mode": arg["mode"],
            "start_x": arg["start_x"], "start_y": arg["start_y"],
            "start_theta": arg["start_theta"]}]))
    for package, name in MODULES:
        overrides = {"use_sim_time": True, "profile": arg["profile"]}
        if name == "us_vir":
            overrides["map"] = arg["world"]
        actions.append(Node(package=package, executable=name, output="screen",
                            parameters=[_config(package, name), overrides]))
    actions.append(Node(
        package="hilare", executable="viz", output="screen",
        condition=IfCondition(arg["viz"]),
        parameters=[{"use_sim_time": True, "world": arg["world"],
                     "profile": arg["profile"]}]))
    return LaunchDescription(actions)
