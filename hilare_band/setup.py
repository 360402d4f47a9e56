from glob import glob

from setuptools import find_packages, setup

PACKAGE = "hilare_band"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
        (f"share/{PACKAGE}/scenarios", glob("scenarios/*.yaml")),
        (f"share/{PACKAGE}/scenarios/worlds", glob("scenarios/worlds/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Hilare2 ROS 2 team",
    maintainer_email="hilare2@example.org",
    description="Band: elastic band, nonholonomic bubble band, Bezier execution (thesis ch. 5-7).",
    license="Apache-2.0",
    entry_points={"console_scripts": ["band = hilare_band.node:main"]},
)
