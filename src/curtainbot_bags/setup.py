"""ament_python package curtainbot_bags; installs the recorder's parameters (config/recording.yaml)."""

from setuptools import find_packages, setup

package_name = "curtainbot_bags"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
        (f"share/{package_name}/config", ["../../config/recording.yaml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="CurtainBot controls team",
    maintainer_email="controls@curtainbot.dev",
    description="CurtainBot bags: MCAP recording, analysis reports, replay and WBC regression.",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "bag_recorder = curtainbot_bags.recorder_node:main",
            "analyze_bag = curtainbot_bags.analysis:main",
            "replay_bag = curtainbot_bags.replay_node:main",
            "wbc_regression = curtainbot_bags.wbc_regression:main",
        ],
    },
)
