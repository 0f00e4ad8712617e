"""ament_python package curtainbot_sim."""

from setuptools import find_packages, setup

package_name = "curtainbot_sim"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
        (f"share/{package_name}/config", ["../../config/sim.yaml", "../../config/scenarios.yaml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="CurtainBot controls team",
    maintainer_email="controls@curtainbot.dev",
    description="curtainbot_sim",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={"console_scripts": ["machine = curtainbot_sim.sim_node:main"]},
)
