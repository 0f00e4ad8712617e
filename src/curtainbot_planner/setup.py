"""ament_python package of the planner; installs its parameter file config/planner.yaml."""

from pathlib import Path

from setuptools import find_packages, setup

package_name = "curtainbot_planner"
workspace_config = Path("..", "..", "config")

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
        (f"share/{package_name}/config", [str(workspace_config / "planner.yaml")]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="CurtainBot controls team",
    maintainer_email="controls@curtainbot.dev",
    description="CurtainBot planner: gaits, fixed-point turning and the installation tasks as ROS 2 actions.",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={"console_scripts": ["planner = curtainbot_planner.planner_node:main"]},
)
