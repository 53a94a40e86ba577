"""Compile a chain's forward kinematics and Jacobian into straight-line Python.

Solvers evaluate FK and the Jacobian of the same chain thousands of times per second, on
3-vectors where numpy's per-call cost dominates. The interpreted loop in
:mod:`~servokin.kinematics.chain` spends most of its time multiplying by the zeros and ones of
a square-mounted arm (identity base frame, principal axes, offsets along one axis). Here the
chain is unrolled once, symbolically, with those constants folded away, and the remaining
arithmetic is written out as a small function and compiled. For the study's arm the tip comes
down to a few dozen multiplications.

The generated code is plain arithmetic on floats (``cos``/``sin`` of the joint values, sums of
products with the file's constants): no loops, no calls besides the two trig functions. The
tests hold it equal to the interpreted loop and to an independent numpy reference, for arms
with tilted axes, fixed rotations and prismatic joints. ``source`` keeps the text for reading.

Solver steps are unrolled per chain the same way, with the chain's limits and step caps
written in: on position goals damped least squares and the Jacobian (pseudo-)inverse method
(``position_steps``), on pose goals the stacked system, Newton, gradient and CCD steps
(``pose_steps``). Each computes the same numbers in the same order as its reference in
:mod:`~servokin.kinematics.methods` or :mod:`~servokin.kinematics.goals` (the tests hold them
equal) and hands the rare branches back to it. ``writer`` is what they are written with.
"""

from __future__ import annotations

from .frame_steps import compile_frame_system
from .forward import compile_chain, compile_position_reader, compile_tip_and_tool
from .pose_steps import (compile_ccd_sweep, compile_newton_step, compile_pattern_trial,
                         compile_pose_system, compile_spd_solve)
from .position_steps import (compile_dls_locked_step, compile_dls_step, compile_jacobian_step,
                             compile_jacobian_stepper)
from .searches import compile_dls_search

__all__ = ["compile_ccd_sweep", "compile_chain", "compile_dls_locked_step", "compile_dls_search",
           "compile_dls_step", "compile_frame_system", "compile_jacobian_step", "compile_jacobian_stepper",
           "compile_newton_step",
           "compile_pattern_trial", "compile_pose_system", "compile_position_reader",
           "compile_spd_solve", "compile_tip_and_tool"]
