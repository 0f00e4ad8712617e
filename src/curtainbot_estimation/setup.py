"""ament_python package curtainbot_estimation: the base state from what the machine measures."""

from setuptools import find_packages, setup

package_name = "curtainbot_estimation"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
        (f"share/{package_name}/config", ["../../config/estimation.yaml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="CurtainBot controls team",
    maintainer_email="controls@curtainbot.dev",
    description="CurtainBot state estimation: the base from IMU, leg kinematics and foot contact.",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={"console_scripts": ["base_estimator = curtainbot_estimation.estimator_node:main"]},
)
