"""ament_python package tamp_sim_bridge; also installs with pip (pip install -e tamp_sim_bridge)."""

from setuptools import find_packages, setup

PACKAGE = "tamp_sim_bridge"

setup(
    name=PACKAGE,
    version="0.1.0",
    description="Stochastic MuJoCo execution world behind simulated OptiTrack and UR5 topics.",
    packages=find_packages(exclude=["test", "tests"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", ["config/sim_bridge.params.yaml"]),  # params_example's
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    python_requires=">=3.10",
    entry_points={"console_scripts": ["tamp-sim-bridge = tamp_sim_bridge.bridge_node:main"]},
)
