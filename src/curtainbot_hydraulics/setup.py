"""ament_python package curtainbot_hydraulics; installs the CAN database and the driver's parameters."""

from pathlib import Path

from setuptools import find_packages, setup

package_name = "curtainbot_hydraulics"
workspace_config = Path("..", "..", "config")

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
        (
            f"share/{package_name}/config",
            [str(workspace_config / "curtainbot.dbc"), str(workspace_config / "hydraulics.yaml")],
        ),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="CurtainBot controls team",
    maintainer_email="controls@curtainbot.dev",
    description="CurtainBot hydraulics driver: 30 cylinders over CAN, safety, simulated motion controller.",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "hydraulics_driver = curtainbot_hydraulics.driver_node:main",
            "hydraulics_sim = curtainbot_hydraulics.simulated_machine:main",
            "generate_dbc = curtainbot_hydraulics.can_database:main",
        ],
    },
)
