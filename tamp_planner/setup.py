"""ament_python package tamp_planner; also installs with pip (pip install -e tamp_planner)."""

from setuptools import find_packages, setup

PACKAGE = "tamp_planner"

setup(
    name=PACKAGE,
    version="0.1.0",
    description="Task-adaptive pushing planner (TAMPC, UAMPC, MPC) on MuJoCo, and its node.",
    packages=find_packages(exclude=["test", "tests"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", ["params/planner_node.params.yaml"]),  # params_example's
    ],
    install_requires=["setuptools"],
    # `tamp sweep --ray ADDRESS`: episodes as tasks on a Ray cluster (pip install .[ray])
    extras_require={"ray": ["ray>=2.40"]},
    zip_safe=True,
    python_requires=">=3.10",
    entry_points={"console_scripts": [
        "tamp = tamp_planner.cli:main",
        "tamp-planner-node = tamp_planner.ros.planner_node:main",
    ]},
)
