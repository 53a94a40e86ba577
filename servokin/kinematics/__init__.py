"""Kinematics: arm model, forward kinematics, Jacobian, workspace and IK solvers (numpy only).

    from servokin.kinematics import load_arm, solve
    arm = load_arm("calibration/thesis-arm.toml")
    result = solve(arm, (2.0, 5.5, 2.0))          # closed form where possible
    result.angles_deg, result.error, result.converged, result.message

Modules: ``description`` (servokin's TOML format and its validation), ``urdf`` (reading a URDF
into the same description), ``armfile`` (reading either), ``chain`` (a chain compiled to flat
constants: FK and Jacobian in plain floats), ``armmodel`` (:class:`Arm`, workspace),
``analytic`` (closed form, scalar and vectorised), ``iterative`` (CCD and the Jacobian family
with limits, stall detection and seeded restarts), ``nearest`` (the nearest reachable point of
a target out of reach: bounded Levenberg-Marquardt from ranked probe poses), ``solve`` (the one
call shape), ``constants`` (tolerances).
"""

from .armmodel import Arm, ForwardKinematics, Workspace, load_arm
from .description import ArmSpec, Joint, Tip, parse_arm
from .solve import SOLVERS, SolveResult, analytic_batch, solve

__all__ = ["Arm", "ArmSpec", "ForwardKinematics", "Joint", "SOLVERS", "SolveResult", "Tip",
           "Workspace", "analytic_batch", "load_arm", "parse_arm", "solve"]
