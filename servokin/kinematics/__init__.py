"""Kinematics: arm model, forward kinematics, Jacobian, workspace and IK solvers (numpy only).

    from servokin.kinematics import load_arm, solve
    arm = load_arm("calibration/thesis-arm.toml")
    result = solve(arm, (2.0, 5.5, 2.0))          # closed form where possible
    result.angles_deg, result.error, result.converged, result.message

Modules: ``description`` (servokin's TOML format and its validation), ``urdf`` (reading a URDF
into the same description), ``armfile`` (reading either), ``chain`` (a chain compiled to flat
constants: FK and Jacobian in plain floats) and ``codegen`` (the generated fast paths),
``armmodel`` (:class:`Arm`, workspace), ``closed`` (the closed forms, one module per
geometry), ``goals`` (what a solve meets: a position, a pose, a full orientation; their
error rows), ``methods`` (the iterative methods, one module each, and their registry),
``search`` (the one search driver) and ``restarts`` (where later searches start),
``nearest`` (the nearest reachable point of a target out of reach), ``priority`` (the part
of a full orientation met first, or a weighted compromise, where both cannot be met),
``solve`` (the one call shape; ``solve_frame`` its full-orientation path) and ``result``
(:class:`SolveResult`), ``rotations`` (matrices, quaternions w, x, y, z, roll-pitch-yaw,
slerp), ``vec3`` and ``linalg3`` (small vector and 3 x 3 algebra), ``checks``
(validators), ``constants`` (tolerances).

    result = solve(arm, (0.4, 0.1, 0.5), orientation=[[1, 0, 0], [0, -1, 0], [0, 0, -1]])
    result.orientation_error_deg, result.met
"""

from .armmodel import Arm, ForwardKinematics, Workspace, load_arm
from .description import ArmSpec, Joint, Tip, parse_arm
from .methods import METHODS, Method
from .result import FrameOutcome, SolveResult
from .solve import SOLVERS, analytic_batch, solve

__all__ = ["Arm", "ArmSpec", "ForwardKinematics", "FrameOutcome", "Joint", "METHODS", "Method",
           "SOLVERS", "SolveResult", "Tip", "Workspace", "analytic_batch", "load_arm",
           "parse_arm", "solve"]
