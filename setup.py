"""Package discovery lives here only because pyproject.toml cannot combine automatic discovery
with one mapped folder: the top-level calibration/ folder (the arm descriptions and calibration
files users copy) is also shipped as servokin._calibration, so the defaults work from any
directory, also after a non-editable install. Everything else is in pyproject.toml."""

from setuptools import find_packages, setup

setup(
    packages=find_packages(include=["servokin", "servokin.*"]) + ["servokin._calibration"],
    package_dir={"servokin._calibration": "calibration"},
)
