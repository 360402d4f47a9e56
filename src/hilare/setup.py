from glob import glob

from setuptools import find_packages, setup

PACKAGE = "hilare"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={"hilare.models": ["worlds/*.yaml", "profiles/*.yaml"],
                  "hilare.genom": ["*.xml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
        (f"share/{PACKAGE}/scenarios", glob("scenarios/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Hilare2 ROS 2 team",
    maintainer_email="hilare2@example.org",
    description="GenoM-on-ROS 2 framework and base modules of the Hilare2 suite",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "counter = hilare.counter.node:main",
            "loco = hilare.loco.node:main",
            "us = hilare.us.node:main",
            "laser = hilare.laser.node:main",
            "us_vir = hilare.us_vir.node:main",
            "pilo = hilare.pilo.node:main",
            "viz = hilare.viz.node:main",
            "hilare = hilare.cli:main",
        ],
    },
)
