"""ament_python package of the robot model; installs the URDF and the workspace's robot config."""

from pathlib import Path

from setuptools import find_packages, setup

package_name = "curtainbot_model"
workspace_config = Path("..", "..", "config")

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
        (f"share/{package_name}/urdf", ["urdf/curtainbot.urdf"]),
        (f"share/{package_name}/config", [str(workspace_config / "robot.yaml")]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="CurtainBot controls team",
    maintainer_email="controls@curtainbot.dev",
    description="CurtainBot robot model: URDF, leg kinematics, cylinder geometry.",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "generate_urdf = curtainbot_model.urdf_generator:main",
            "model_report = curtainbot_model.model_report:main",
        ],
    },
)
