"""The workspace as built by `make setup`: every package installed, indexed and importable."""

from __future__ import annotations

import importlib
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_share_directory

ROOT = Path(__file__).resolve().parents[1]
PYTHON_PACKAGES = ["hilare", "hilare_avoid", "hilare_sbc", "hilare_band", "hilare_sim"]
ALL_PACKAGES = ["hilare_msgs", *PYTHON_PACKAGES]


@pytest.mark.parametrize("package", ALL_PACKAGES)
def test_package_is_in_the_ament_index_with_its_manifest(package: str) -> None:
    share = Path(get_package_share_directory(package))
    manifest = (share / "package.xml").read_text()
    assert f"<name>{package}</name>" in manifest and 'format="3"' in manifest


@pytest.mark.parametrize("package", PYTHON_PACKAGES)
def test_python_package_imports_from_the_install_space(package: str) -> None:
    module = importlib.import_module(package)
    assert module.__doc__ and len(module.__doc__) > 20


def test_ros_run_entry_points_are_installed_where_ros2_run_looks() -> None:
    lib = ROOT / "install" / "hilare" / "lib" / "hilare"
    for executable in ("counter", "hilare"):
        assert os.access(lib / executable, os.X_OK), f"{executable} missing in {lib}"


def test_config_files_are_installed_to_share() -> None:
    share = Path(get_package_share_directory("hilare"))
    assert (share / "config" / "counter.yaml").is_file()


def test_the_launch_file_starts_every_installed_module_with_its_installed_config() -> None:
    """``ros2 launch`` is not available as a wheel: the file is checked statically here (its
    node list against the installed entry points and configs); a ROS install runs it."""
    import ast

    from hilare_sim.processes import EXECUTABLES

    share = Path(get_package_share_directory("hilare_sim"))
    launch = share / "launch" / "hilare.launch.py"
    tree = ast.parse(launch.read_text())
    assigned = {t.id: node.value for node in tree.body if isinstance(node, ast.Assign)
                for t in node.targets if isinstance(t, ast.Name)}
    modules = ast.literal_eval(assigned["MODULES"])
    expected = {v for k, v in EXECUTABLES.items() if k != "sim"}
    assert set(modules) == expected, "the launch file and the process runtime disagree"
    for package, name in [*modules, ("hilare_sim", "sim")]:
        prefix = Path(get_package_share_directory(package)).parents[1]
        assert os.access(prefix / "lib" / package / name, os.X_OK), (package, name)
    for package, name in [*modules, ("hilare_sim", "hilare_sim")]:
        config = Path(get_package_share_directory(package)) / "config" / f"{name}.yaml"
        assert config.read_text().count(f"/{name}:") == 1, config  # the node's own section
    defaults = {a[0]: a[1] for a in ast.literal_eval(assigned["ARGUMENTS"])}
    from hilare.models.world import World
    assert World.from_yaml(defaults["world"]).obstacles  # a shipped world


def test_interfaces_import_and_carry_the_genom_constants() -> None:
    from hilare.genom.states import ActivityState as CoreState
    from hilare_msgs.msg import ActivityState, ControlPoster, Report
    from hilare_msgs.srv import Abort

    assert Report.OK == 0 and Abort.Request.ALL == -1
    assert ControlPoster.ZOMBIE == 1
    for state in CoreState:
        assert getattr(ActivityState, state.name) == state.value


def test_counter_executable_stops_with_a_clear_message_on_bad_parameters(tmp_path: Path) -> None:
    counter = ROOT / "install" / "hilare" / "lib" / "hilare" / "counter"
    bad = tmp_path / "bad.yaml"
    bad.write_text("/counter:\n  ros__parameters:\n    step: 0\n")
    env = dict(os.environ)
    done = subprocess.run(
        [sys.executable, str(counter), "--ros-args", "--params-file", str(bad)],
        capture_output=True, text=True, timeout=60, env=env, check=False,
    )
    assert done.returncode == 2, done.stderr
    assert "step must be non-zero" in done.stderr


def test_setup_is_a_quick_no_op_when_nothing_changed() -> None:
    bash = shutil.which("bash")
    assert bash
    done = subprocess.run(
        [bash, str(ROOT / "scripts" / "setup.sh")], capture_output=True, text=True,
        timeout=120, check=False,
    )
    assert done.returncode == 0, done.stderr
    assert "colcon build" not in done.stdout and "installing" not in done.stdout


def test_framework_demonstration_meets_every_expectation() -> None:
    from hilare.counter import demo

    lines: list[str] = []
    failures = demo.run(printer=lines.append)
    text = "\n".join(lines)
    assert failures == 0, text
    for expected in ("[ok ] intermediate reply", "interrupted by count_to#",
                     "STALE_POSTER", "frozen by zombie activity", "every expectation met"):
        assert expected in text


def _toolbox(tmp_path: Path, tools: list[str]) -> Path:
    """A PATH directory holding only ``tools`` (links to the real ones)."""
    box = tmp_path / "bin"
    box.mkdir()
    for tool in tools:
        found = shutil.which(tool)
        assert found, tool
        (box / tool).symlink_to(found)
    return box


def test_setup_names_a_missing_prerequisite(tmp_path: Path) -> None:
    box = _toolbox(tmp_path, ["bash", "python3.11", "gcc", "g++", "make", "git", "dirname",
                              "cat", "sha256sum", "cut", "head", "awk", "sort"])
    done = subprocess.run(
        ["bash", str(ROOT / "scripts" / "setup.sh")], capture_output=True, text=True,
        timeout=60, env={"PATH": str(box), "HOME": str(tmp_path)}, check=False,
    )
    assert done.returncode != 0
    assert "cmake not found" in done.stderr and "apt-get install" in done.stderr


def test_setup_refuses_a_python_that_is_not_3_11(tmp_path: Path) -> None:
    box = _toolbox(tmp_path, ["bash", "gcc", "g++", "cmake", "make", "git", "dirname"])
    fake = box / "python3"
    fake.write_text("#!/bin/sh\nexit 1\n")  # answers "not 3.11" to the version check
    fake.chmod(0o755)
    done = subprocess.run(
        ["bash", str(ROOT / "scripts" / "setup.sh")], capture_output=True, text=True,
        timeout=60, env={"PATH": str(box), "HOME": str(tmp_path)}, check=False,
    )
    assert done.returncode != 0 and "Python 3.11 is required" in done.stderr
