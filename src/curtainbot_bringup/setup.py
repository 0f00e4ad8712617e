"""ament_python package curtainbot_bringup: the graphs as data, their launch files and the launch-free runner."""

from glob import glob

from setuptools import find_packages, setup

package_name = "curtainbot_bringup"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
        (f"share/{package_name}/launch", sorted(glob("launch/*.launch.py"))),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="CurtainBot controls team",
    maintainer_email="controls@curtainbot.dev",
    description="CurtainBot bringup: one description per graph, launch files for the robot's PC, the run_graph runner.",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "run_graph = curtainbot_bringup.run_graph:main",
            "run_scenario = curtainbot_bringup.scenario_runner:main",
            "estimation_replay = curtainbot_bringup.estimation_replay:main",
        ]
    },
)
