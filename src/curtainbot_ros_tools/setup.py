"""ament_python package curtainbot_ros_tools: graph checks every node package uses."""

from setuptools import find_packages, setup

package_name = "curtainbot_ros_tools"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="CurtainBot controls team",
    maintainer_email="controls@curtainbot.dev",
    description="CurtainBot graph checks: one node per name, one source per topic.",
    license="Apache-2.0",
    tests_require=["pytest"],
)
