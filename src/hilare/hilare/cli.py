"""The ``hilare`` command: one entry point for the suite's tools."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from typing import Optional


def _demo_framework(args: argparse.Namespace) -> int:
    from hilare.counter import demo
    from hilare.testing import isolate_ros_environment

    if not args.connect:
        isolate_ros_environment()
    failures = demo.run(connect=args.connect)
    return 1 if failures else 0


def _scenario_run(args: argparse.Namespace) -> int:
    from hilare.testing import isolate_ros_environment

    try:
        from hilare.recording.recorder import RecordingError
        from hilare_sim.scenario import run_scenario
        from hilare_sim.scenario_spec import ScenarioError, load_scenario
    except ImportError as exc:
        print(f"error: the scenario runner needs the hilare_sim package: {exc}", file=sys.stderr)
        return 2
    isolate_ros_environment()
    failed = 0
    for path in args.files:
        try:
            scenario = load_scenario(path)
        except ScenarioError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        record = args.record if len(args.files) == 1 or args.record is None else (
            f"{args.record}_{scenario.name}")
        try:
            result = run_scenario(scenario, printer=print if args.verbose else None,
                                  processes=args.processes, record=record)
        except RecordingError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        print(result.report())
        failed += not result.passed
    return 1 if failed else 0


PROCESSES_FACTOR = 0.5
"""``hilare mission --processes``: half real time. The nine processes of a mission need more
than the two cores of the reference machine at real time (measured 0.8x reached at 1x, with
the sonar's segments older than Avoid's 0.5 s sensor timeout); at 0.5x every phase passes."""


def _mission(args: argparse.Namespace) -> int:
    """Run a mission (the default lab mission unless a file is given): progress while it runs,
    a recording, the summary table per phase and a plot of the run."""
    import time

    from hilare.testing import isolate_ros_environment

    try:
        from hilare.recording.recorder import RecordingError
        from hilare_sim.missions import DEFAULT_MISSION
        from hilare_sim.scenario import run_scenario
        from hilare_sim.scenario_spec import ScenarioError, load_scenario
    except ImportError as exc:
        print(f"error: missions need the hilare_sim package: {exc}", file=sys.stderr)
        return 2
    path = args.file or str(DEFAULT_MISSION)
    try:
        mission = load_scenario(path)
    except ScenarioError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if not mission.phases:
        print(f"error: {path} has no phases (run plain scenarios with hilare scenario run)",
              file=sys.stderr)
        return 2
    record = None if args.no_record else (
        args.record or os.path.join("runs", f"{mission.name}_{time.strftime('%Y%m%d-%H%M%S')}"))
    if record is not None and os.path.exists(record):
        print(f"error: {record} exists; give a new --record directory", file=sys.stderr)
        return 2
    if record is not None:
        os.makedirs(os.path.dirname(os.path.abspath(record)), exist_ok=True)
    isolate_ros_environment()
    mode = "real time" if args.realtime else "fast mode"
    where = "each node in its own process" if args.processes else "in one process"
    print(f"mission {mission.name}: {len(mission.phases)} phases, {mode}, {where}"
          + (f", recording to {record}" if record else ""))
    try:
        result = run_scenario(mission, printer=print, processes=args.processes, record=record,
                              realtime=args.realtime, progress_every=args.progress,
                              realtime_factor=args.factor)
    except RecordingError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.verbose:
        print(result.report())
    print()
    print(result.summary())
    factor = result.sim_time / result.wall_time if result.wall_time > 0 else float("inf")
    print(f"{'PASSED' if result.passed else 'FAILED'}: {result.sim_time:.1f} s of simulated "
          f"time in {result.wall_time:.1f} s of wall time ({factor:.1f}x)")
    if result.process_cpu:
        print("CPU per process (% of one core per second of simulated time): " + ", ".join(
            f"{name} {100.0 * cpu / max(result.sim_time, 1e-9):.1f}"
            for name, cpu in sorted(result.process_cpu.items(), key=lambda kv: -kv[1])))
    if result.recording_error:
        print(f"recording error: {result.recording_error}")
    if result.recording and not args.no_plot:
        print(f"recording: {result.recording}")
        try:
            from hilare.viz.plot import plot_recording
            from hilare.viz.run_record import PlotError

            drawn = plot_recording(result.recording,
                                   os.path.join(result.recording, "mission.png"))
            print(f"plot: {drawn.output}")
        except (ImportError, PlotError, ValueError) as exc:
            print(f"plot: not drawn ({exc})")
    return 0 if result.passed else 1


def _record(args: argparse.Namespace) -> int:
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.node import Node
    from rclpy.parameter import Parameter

    from hilare.genom.runtime import make_executor
    from hilare.genom.transport import TransportProfileError, use_fastdds_profile
    from hilare.recording.recorder import Recorder, RecordingError, prepare_directory

    try:
        # before the participant exists: a shared-memory port queue that outlasts a stall
        use_fastdds_profile()
        prepare_directory(args.directory)  # fail before ROS starts
    except (RecordingError, TransportProfileError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    rclpy.init()
    executor = make_executor()
    node = Node("hilare_recorder", parameter_overrides=(
        [Parameter("use_sim_time", value=True)] if args.use_sim_time else []))
    recorder = None
    try:
        recorder = Recorder(node, args.directory, topics=args.topics,
                            compression=args.compression)
        executor.add_node(node)
        print(f"recording to {recorder.path} (Ctrl-C to stop)", file=sys.stderr)
        while rclpy.ok() and recorder.error is None:
            executor.spin_once(timeout_sec=0.1)
    except RecordingError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if recorder is not None:
            recorder.close()
            print(f"recorded {recorder.message_count} messages on {len(recorder.topics)} "
                  f"topics in {args.directory}", file=sys.stderr)
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    if recorder is not None and recorder.error is not None:
        print(f"error: {recorder.error}", file=sys.stderr)
        return 1
    return 0


def _info(args: argparse.Namespace) -> int:
    from hilare.recording.bag_info import BagInfoError, read_bag_info

    try:
        print(read_bag_info(args.directory).report())
    except BagInfoError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


def _plot(args: argparse.Namespace) -> int:
    from hilare.viz.run_record import PlotError

    try:
        from hilare.viz.plot import plot_recording
    except ImportError as exc:
        print(f"error: hilare plot needs matplotlib ({exc}); install requirements/python.txt",
              file=sys.stderr)
        return 2
    output = args.output or f"{os.path.normpath(args.directory)}.png"
    try:
        result = plot_recording(args.directory, output, world=args.world, profile=args.profile,
                                every=args.every)
    except (PlotError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for note in result.notes:
        print(f"note: {note}", file=sys.stderr)
    print(f"{result.output}: {result.snapshots} snapshots; drawn: {', '.join(result.layers)}")
    return 0


def _bag_reindex(args: argparse.Namespace) -> int:
    from hilare.recording.recorder import RecordingError
    from hilare.recording.reindex import reindex

    try:
        result = reindex(args.directory, compression=args.compression)
    except RecordingError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    state = "complete" if result.complete else f"damaged (kept as {result.damaged_copy})"
    print(f"{result.path}: {result.messages} messages on {result.topics} topics recovered; "
          f"the original file was {state}; metadata.yaml rewritten")
    return 0


def _replay(args: argparse.Namespace) -> int:
    from hilare.recording.replay_options import ReplayError, ReplayOptions, parse_remaps

    try:
        options = ReplayOptions(
            path=args.bag, rate=args.rate, loop=args.loop, topics=args.topics,
            exclude=args.exclude, remaps=parse_remaps(args.remap or []),
            start_offset=args.start_offset, duration=args.duration,
            clock_hz=args.clock or 0.0, delay=args.delay, start_paused=args.start_paused,
            quiet=args.quiet, qos_overrides_path=args.qos_profile_overrides_path)
    except ReplayError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    from hilare.recording.replay import run_replay

    return run_replay(options)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``hilare``."""
    parser = argparse.ArgumentParser(
        prog="hilare",
        description="Hilare2 GenoM-on-ROS 2 suite: demonstrations and tools.",
    )
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    demo = commands.add_parser(
        "demo-framework",
        help="walk through every framework feature on the counter module",
        description="Start the counter module in process (or use a running one with "
        "--connect) and exercise control and execution requests, interruption, concurrent "
        "activities, bad requests, poster tracking, staleness, ZOMBIE and abort.",
    )
    demo.add_argument(
        "--connect",
        action="store_true",
        help="talk to a counter started elsewhere (ros2 run hilare counter) in the "
        "current ROS_DOMAIN_ID instead of starting one",
    )
    demo.set_defaults(run=_demo_framework)
    scenario = commands.add_parser("scenario", help="scenario files (ARCHITECTURE §6)")
    scenario_commands = scenario.add_subparsers(dest="scenario_command", required=True,
                                                metavar="ACTION")
    run = scenario_commands.add_parser(
        "run", help="run scenario files in process and check their expectations",
        description="Start the simulator and the scenario's modules in one process on "
        "simulated time, play the request script, check the expectations, print a report. "
        "Exit code 1 when a scenario fails, 2 when a file is malformed.")
    run.add_argument("files", nargs="+", help="scenario YAML files")
    run.add_argument("-v", "--verbose", action="store_true", help="print each step as it ends")
    run.add_argument("--processes", action="store_true",
                     help="start the simulator and each module in its own process (as on the "
                     "robot) instead of in this one")
    run.add_argument("--record", metavar="DIR",
                     help="record every topic of the run into the new directory DIR "
                     "(rosbag2-style MCAP; DIR_<scenario> when several files are given)")
    run.set_defaults(run=_scenario_run)
    mission = commands.add_parser(
        "mission", help="run the default mission (or a mission file): every module, phase by "
        "phase",
        description="Run a mission: a scenario in phases (Pilo with Avoid, Band, SBC in the "
        "shipped lab), in fast mode on simulated time unless --realtime. Prints progress, "
        "records the run, ends with a table per phase (report, time, distance, minimum "
        "clearance, collisions) and the path of a plot. Exit code 1 when a phase fails.")
    mission.add_argument("file", nargs="?", help="mission YAML file (default: the lab mission)")
    mission.add_argument("--realtime", action="store_true",
                         help="simulated time follows the wall clock")
    mission.add_argument("--processes", action="store_true",
                         help="start the simulator and each module in its own process")
    mission.add_argument("--factor", type=float, default=PROCESSES_FACTOR, metavar="X",
                         help="with --processes: the simulator runs at most X times faster "
                         f"than real time (default {PROCESSES_FACTOR:g}: nine Python "
                         "processes need about 1.3 of the two cores per simulated second)")
    mission.add_argument("--record", metavar="DIR",
                         help="recording directory (default: runs/<mission>_<date-time>)")
    mission.add_argument("--no-record", action="store_true", help="do not record (no plot)")
    mission.add_argument("--no-plot", action="store_true", help="do not draw the plot")
    mission.add_argument("--progress", type=float, default=5.0, metavar="S",
                         help="a progress line every S seconds of simulated time (default 5)")
    mission.add_argument("-v", "--verbose", action="store_true",
                         help="print the full report (every step and expectation)")
    mission.set_defaults(run=_mission)
    bag = commands.add_parser("bag", help="maintenance of recordings")
    bag_commands = bag.add_subparsers(dest="bag_command", required=True, metavar="ACTION")
    reindex = bag_commands.add_parser(
        "reindex", help="rebuild the MCAP summary and metadata.yaml of a recording whose "
        "recorder died (keeps every complete record)")
    reindex.add_argument("directory", help="the recording directory")
    reindex.add_argument("--compression", default="zstd", choices=("zstd", "lz4", "none"),
                         help="chunk compression of the rebuilt file")
    reindex.set_defaults(run=_bag_reindex)
    record = commands.add_parser(
        "record", help="record topics to a rosbag2-style MCAP directory (ARCHITECTURE §7)",
        description="Record the given topics (all when --topics is not given) until Ctrl-C "
        "into DIR: one MCAP file (ros2 profile, CDR, ros2msg schemas, offered QoS) and "
        "metadata.yaml. DIR must not exist or be empty. Exit code 2 when it cannot be used.")
    record.add_argument("directory", metavar="DIR", help="output directory")
    record.add_argument("--topics", nargs="+", metavar="TOPIC", help="topics to record")
    record.add_argument("--compression", choices=["none", "zstd", "lz4"], default="zstd",
                        help="MCAP chunk compression (default zstd)")
    record.add_argument("--use-sim-time", action="store_true",
                        help="date messages with /clock instead of the wall clock")
    record.set_defaults(run=_record)
    replay = commands.add_parser(
        "replay", help="publish a recording again with its timing and QoS (ARCHITECTURE §7)",
        description="Publish the recorded messages of DIR (a recording directory or an .mcap "
        "file) with their recorded timing and each topic's recorded QoS (latched posters stay "
        "latched), like ros2 bag play. Controls: services /hilare_player/{pause,resume,"
        "toggle_paused,play_next,is_paused} (std_srvs/Trigger), parameter rate; on a "
        "terminal space, s, up/down, q. Exit code 2 when DIR or an option is unusable, 1 "
        "when the replay stopped on an error.")
    replay.add_argument("bag", metavar="DIR", help="recording directory or .mcap file")
    replay.add_argument("-r", "--rate", type=float, default=1.0,
                        help="rate factor (> 0; default 1: recorded timing)")
    replay.add_argument("-l", "--loop", action="store_true", help="start again at the end")
    replay.add_argument("--topics", nargs="+", metavar="TOPIC",
                        help="replay only these recorded topics")
    replay.add_argument("--exclude", metavar="REGEX",
                        help="do not replay the topics this regular expression matches in full")
    replay.add_argument("-m", "--remap", action="append", metavar="OLD:=NEW",
                        help="publish recorded topic OLD on NEW (repeatable)")
    replay.add_argument("--start-offset", type=float, default=0.0, metavar="S",
                        help="start S recorded seconds into the recording")
    replay.add_argument("--duration", type=float, metavar="S",
                        help="play only S recorded seconds (from the start offset)")
    # const: rosbag2's default frequency (replay_options.DEFAULT_CLOCK_HZ)
    replay.add_argument("--clock", type=float, nargs="?", const=40.0, metavar="HZ",
                        help="publish /clock from the recorded timeline at HZ (default 40), "
                        "for nodes with use_sim_time")
    replay.add_argument("-d", "--delay", type=float, default=0.0, metavar="S",
                        help="wait S wall seconds before playing (lets readers connect)")
    replay.add_argument("-p", "--start-paused", action="store_true",
                        help="start paused (resume with space or ~/resume)")
    replay.add_argument("-q", "--quiet", action="store_true", help="no progress line")
    replay.add_argument("--qos-profile-overrides-path", metavar="FILE",
                        help="YAML {topic: {reliability, durability, history, depth, ...}} "
                        "offered instead of the recorded QoS")
    replay.set_defaults(run=_replay)
    info = commands.add_parser(
        "info", help="summarize a recording: duration, topics, counts, types, QoS, size",
        description="Read DIR/metadata.yaml (or the MCAP summary when it is missing or "
        "malformed) and print what the recording holds. Exit code 2 when DIR is not one.")
    info.add_argument("directory", metavar="DIR", help="recording directory or .mcap file")
    info.set_defaults(run=_info)
    plot = commands.add_parser(
        "plot", help="draw a recorded run into a PNG: map, trajectories, sensors, timeline",
        description="Draw the run recorded in DIR (hilare record, or scenario run --record): "
        "known and unknown obstacles, true and odometric trajectories, references, the "
        "footprint, laser hits, sonar echoes and segments at snapshot instants, and a timeline "
        "of requests and reports. The map comes from the recording's /viz/world unless "
        "--world is given. Exit code 2 when DIR cannot be plotted.")
    plot.add_argument("directory", metavar="DIR", help="recording directory or .mcap file")
    plot.add_argument("-o", "--output", metavar="PNG",
                      help="image file to write (default: DIR.png next to DIR)")
    plot.add_argument("--world", metavar="NAME_OR_YAML",
                      help="world to draw instead of the recorded one (shipped name or file)")
    plot.add_argument("--profile", metavar="NAME_OR_YAML",
                      help="robot profile (default: the recorded one, else hilare2)")
    plot.add_argument("--every", type=float, metavar="SECONDS",
                      help="snapshot period [s] (default: about 6 snapshots over the run)")
    plot.set_defaults(run=_plot)
    return parser


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point of ``hilare``."""
    args = build_parser().parse_args(argv)
    return int(args.run(args))


if __name__ == "__main__":
    sys.exit(main())
