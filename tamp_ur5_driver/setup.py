"""ament_python package tamp_ur5_driver; also installs with pip (pip install -e tamp_ur5_driver)."""

from setuptools import find_packages, setup

PACKAGE = "tamp_ur5_driver"

setup(
    name=PACKAGE,
    version="0.1.0",
    description="UR5 (ur_rtde), Robotiq and OptiTrack (NatNet) behind the sim bridge topics.",
    packages=find_packages(exclude=["test", "tests"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", ["config/calibration.example.yaml",
                                      "config/ur5_driver.params.yaml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    python_requires=">=3.10",
    entry_points={"console_scripts": ["tamp-ur5-driver = tamp_ur5_driver.driver_node:main"]},
)
