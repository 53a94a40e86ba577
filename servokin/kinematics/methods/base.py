"""What an iterative IK method is: its defaults and its steps.

A method is one object (one file per method in this package) that the search driver
(:mod:`~servokin.kinematics.search`) composes with a goal; the driver never asks its name.
It gives

* its defaults: ``gain`` and ``max_iter`` on position goals, ``pose_gain`` on pose goals,
  ``pose_weight`` (the tool axis rows' weight, times the chain's reach: the share of each
  part in a step), ``pose_stall_window`` (how many steps without STALL_IMPROVEMENT end a
  search on a pose goal) and ``pose_hops`` (whether restarts on pose goals hop around the
  best pose between seeds);
* ``reads``: what its steps need from the state, the Jacobian (normal equations on pose
  goals) or the joint axes (``"axes"``: CCD);
* ``stall_floor(gain)``: the least relative gain over STALL_WINDOW steps that keeps a search
  on a position goal going;
* ``orientation_weight``: the full-orientation rows' weight, times the chain's reach;
* ``position_stepper(problem, gain)`` and ``pose_stepper(problem, gain)``: its step for one
  search on a position goal (the state of :mod:`~servokin.kinematics.goals.position`) and on a
  stacked goal given by its normal equations (:mod:`~servokin.kinematics.goals.pose`);
  ``orientation_stepper(problem, gain)`` on a full orientation
  (:mod:`~servokin.kinematics.goals.frame`), by default the pose step (a method whose pose
  step reads the tool axis itself, as CCD's, gives its own);
* ``position_search(problem, q, budget, gain, result)``: optionally, a whole search on a
  position goal with the driver's loop unrolled for the chain (the default solver's), held
  equal to the driver's loop with its position stepper.

A stepper is ``step(q, state, steps) -> (new, state)``, made once per search (what the method
remembers from step to step lives in it): ``steps`` is how many steps this search took before
this one; ``new`` the next pose, within the goal's limits (None: no step can be taken, the
search has stalled); ``state`` the state at ``new`` where the step worked it out anyway, else
None (the driver evaluates).
"""

from __future__ import annotations

from collections.abc import Callable

from ...errors import KinematicsError
from ..constants import STALL_IMPROVEMENT, STALL_WINDOW
from ..goals.position import JACOBIAN

#: ``step(q, state, steps) -> (new pose or None, state at it or None)``
Stepper = Callable[[list, tuple, int], tuple]


class Method:
    """An iterative IK method (see the module docstring). Subclasses set the defaults and
    implement the two steps."""

    #: The name ``solve(solver=...)`` and ``--solver`` know it by.
    name: str = ""
    #: Default step gain on position goals.
    gain: float = 1.0
    #: Default iteration budget on position goals (all searches together).
    max_iter: int = 1000
    #: Default step gain on pose goals.
    pose_gain: float = 1.0
    #: The tool axis rows of a pose goal are scaled by the chain's reach times this.
    pose_weight: float = 0.1
    #: Steps without STALL_IMPROVEMENT that end a search on a pose goal.
    pose_stall_window: int = STALL_WINDOW
    #: Whether restarts on a pose goal hop around the best pose between ranked seeds.
    pose_hops: bool = False
    #: The orientation rows of a full-orientation goal are scaled by the chain's reach times
    #: this (radians to a length: the share of the turn in each step).
    orientation_weight: float = 1.0
    #: What the steps read from the state: the Jacobian, or the joint axes ("axes").
    reads: str = JACOBIAN

    def stall_floor(self, gain: float) -> float:
        """The least relative gain over STALL_WINDOW steps that keeps a position search going
        (a generic floor; a method whose pace is known may set its own)."""
        return STALL_IMPROVEMENT

    def position_stepper(self, problem, gain: float) -> Stepper:
        """The step for one search on a position goal (see the module docstring)."""
        raise KinematicsError(f"the IK method {self.name!r} takes no position goal")

    def pose_stepper(self, problem, gain: float) -> Stepper:
        """The step for one search on a pose goal (see the module docstring)."""
        raise KinematicsError(f"the IK method {self.name!r} takes no pose goal (no approach, "
                              "pitch or roll)")

    def orientation_stepper(self, problem, gain: float) -> Stepper:
        """The step for one search on a full-orientation goal: the pose step, which sees only
        the normal equations (a method whose pose step reads the tool axis overrides it)."""
        return self.pose_stepper(problem, gain)

    def position_search(self, problem, q, budget: int, gain: float, result) -> bool:
        """Run one search on a position goal (``problem``) with the driver's loop unrolled
        for its chain, where the method has such a copy (see codegen.compile_dls_search), and
        say whether it did; False for most methods (the driver's own loop runs)."""
        return False

    def __repr__(self) -> str:
        return f"<IK method {self.name}>"
