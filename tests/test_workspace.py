"""The workspace's layout and package metadata: what colcon, rosdep and `ros2 run` on the
robot's PC rely on, checked here where none of those tools can run."""

from __future__ import annotations

import configparser
import json
import subprocess
from pathlib import Path

import pytest
from catkin_pkg.package import parse_package

WORKSPACE = Path(__file__).resolve().parents[1]
PACKAGES = sorted(p.parent for p in (WORKSPACE / "src").glob("*/package.xml"))
PYTHON_PACKAGES = [p for p in PACKAGES if (p / "setup.py").exists()]

# rosdep keys verified in ros/rosdistro (rosdep/python.yaml, jazzy/distribution.yaml),
# and the ROS 2 Jazzy packages we depend on. A key outside this set must be checked
# against rosdistro before it is added here.
KNOWN_ROSDEP_KEYS = {
    "python3-numpy",
    "python3-scipy",
    "python3-yaml",
    "python3-can",
    "python3-cantools-pip",
    "python3-matplotlib",
    "python3-pytest",
    "python3-hypothesis",
    "python3-pytest-timeout",
    "python3-qpsolvers-pip",
    "python3-mujoco-pip",
    "python3-rosbags-pip",
    "pinocchio",
    "proxsuite",
}
JAZZY_PACKAGES = {
    "ament_cmake",
    "rosidl_default_generators",
    "rosidl_default_runtime",
    "builtin_interfaces",
    "std_msgs",
    "geometry_msgs",
    "sensor_msgs",
    "nav_msgs",
    "diagnostic_msgs",
    "rosgraph_msgs",
    "std_srvs",
    "lifecycle_msgs",
    "action_msgs",
    "rclpy",
    "ament_index_python",
    "launch",
    "launch_ros",
    "ros2launch",
}


def test_layout() -> None:
    names = {p.name for p in PACKAGES}
    assert {
        "curtainbot_msgs",
        "curtainbot_model",
        "curtainbot_planner",
        "curtainbot_wbc",
        "curtainbot_hydraulics",
    } <= names
    for path in ("config/robot.yaml", "colcon.meta", "README.md", ".ci/run", "requirements.lock"):
        assert (WORKSPACE / path).is_file(), path


@pytest.mark.parametrize("package", PACKAGES, ids=lambda p: p.name)
def test_package_xml_is_format_3_with_real_keys(package: Path) -> None:
    manifest = parse_package(str(package / "package.xml"))  # catkin_pkg validates strictly
    assert manifest.package_format == 3
    assert manifest.name == package.name
    workspace_packages = {p.name for p in PACKAGES}
    dependencies = (
        manifest.buildtool_depends
        + manifest.build_depends
        + manifest.exec_depends
        + manifest.test_depends
        + manifest.build_export_depends
    )
    unknown = {d.name for d in dependencies} - KNOWN_ROSDEP_KEYS - JAZZY_PACKAGES - workspace_packages
    assert not unknown, f"{package.name}: unverified rosdep keys {sorted(unknown)}"


@pytest.mark.parametrize("package", PYTHON_PACKAGES, ids=lambda p: p.name)
def test_ament_python_conventions(package: Path) -> None:
    """Scripts go to lib/<pkg> (so `ros2 run` finds them); the ament index marker exists."""
    setup_cfg = configparser.ConfigParser()
    setup_cfg.read(package / "setup.cfg")
    assert setup_cfg["develop"]["script_dir"] == f"$base/lib/{package.name}"
    assert setup_cfg["install"]["install_scripts"] == f"$base/lib/{package.name}"
    assert (package / "resource" / package.name).is_file()
    assert parse_package(str(package / "package.xml")).get_build_type() == "ament_python"
    assert "tests_require" in (package / "setup.py").read_text()


def test_every_package_is_built_and_installed() -> None:
    for package in PACKAGES:
        marker = (
            WORKSPACE
            / "install"
            / package.name
            / "share"
            / "ament_index"
            / "resource_index"
            / "packages"
            / package.name
        )
        assert marker.is_file(), f"{package.name} is not installed"


def test_colcon_meta_is_valid_json_naming_real_packages() -> None:
    meta = json.loads((WORKSPACE / "colcon.meta").read_text())
    assert set(meta["names"]) <= {p.name for p in PACKAGES}


def test_ci_calls_the_readme_test_command() -> None:
    readme = (WORKSPACE / "README.md").read_text()
    ci = (WORKSPACE / ".ci" / "run").read_text()
    assert "make test" in readme and "make run" in readme
    assert [line for line in ci.splitlines() if line and not line.startswith("#")][-1] == "make test"


def test_cmake_path_fix_is_idempotent(tmp_path: Path) -> None:
    """The wheel-builder path rewrite changes a file once, then finds nothing to do."""
    share = tmp_path / "share" / "pkg" / "cmake"
    share.mkdir(parents=True)
    exported = share / "export.cmake"
    exported.write_text(
        'INTERFACE_INCLUDE_DIRECTORIES "/opt/python/cp311-cp311/include/python3.11;'
        '/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include"\n'
    )
    script = WORKSPACE / "scripts" / "fix_cmake_paths.py"
    first = subprocess.run(
        ["python", str(script), str(tmp_path)], capture_output=True, text=True, check=True, timeout=60
    )
    assert "rewrote 1 file" in first.stdout
    text = exported.read_text()
    assert "cp311-cp311" not in text and "numpy" in text
    second = subprocess.run(
        ["python", str(script), str(tmp_path)], capture_output=True, text=True, check=True, timeout=60
    )
    assert "rewrote 0 file" in second.stdout
    assert exported.read_text() == text
