"""ament_python package tamp_bringup; also installs with pip (pip install -e tamp_bringup)."""

from setuptools import find_packages, setup

PACKAGE = "tamp_bringup"

setup(
    name=PACKAGE,
    version="0.1.0",
    description="Bringup of the TAMP stack: nodes, MCAP recording, its check, replay, snapshots.",
    packages=find_packages(exclude=["test", "tests"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    python_requires=">=3.10",
    entry_points={"console_scripts": [
        "tamp-bringup = tamp_bringup.bringup:main",
        "tamp-record = tamp_bringup.record:main",
        "tamp-recording-check = tamp_bringup.recording_check:main",
        "tamp-replay = tamp_bringup.replay:main",
        "tamp-snapshots = tamp_bringup.snapshots:main",
        "tamp-soak-report = tamp_bringup.soak_report:main",
    ]},
)
