"""Closed-form inverse kinematics, one module per chain geometry: each class has a
``for_chain(chain)`` that returns it, or None where the chain is not of its kind.

``shoulder_elbow``: :class:`ClosedForm`, position goals on a two-axis shoulder plus an elbow
(the study's arm). ``yaw_planar_roll``: :class:`YawPlanarRoll`, pose goals on a base yaw,
three parallel pitch joints and a roll joint (the SO-101's arm). ``spherical_wrist``: :class:`SphericalWrist`, full-orientation goals
on six joints whose last three axes meet in a point (Pieper's decoupling).
"""

from __future__ import annotations

from .shoulder_elbow import ClosedForm
from .spherical_wrist import SphericalWrist
from .yaw_planar_roll import YawPlanarRoll

__all__ = ["ClosedForm", "SphericalWrist", "YawPlanarRoll"]
