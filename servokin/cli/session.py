"""Opening what a command needs: the arm, its calibration, a bus, a controller.

The policy is :mod:`servokin.api`'s (the same calls :func:`servokin.open_arm` makes), so a
command and a script can never differ: which calibration goes with which arm (``--arm FILE``
alone: the one beside it named ``<arm>-<something>.toml``, chosen by the port's protocol when
there are several; ``--calibration FILE`` alone: the arm the calibration names), and the
simulated servos of ``mock://`` (the default, afresh every run) and of an unnamed ``sim://``
URL starting at the arm's rest pose. A LeRobot calibration file (``--calibration FILE.json``)
is read as :func:`servokin.api.load_arm_and_calibration` says. The options only configure the
library's recovery policy (:class:`~servokin.controller.RecoveryPolicy`); what a port is, is
the port layer's to say (:func:`servokin.portspec.port_spec`).
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from .. import api
from ..controller import RecoveryPolicy
from ..portspec import port_spec


def load_arm_and_calibration(args: argparse.Namespace):
    """(arm, calibration bound to the arm) for the command-line options."""
    return api.load_arm_and_calibration(args.arm, args.calibration,
                                        port=getattr(args, "port", None))


def is_mock(port: str) -> bool:
    """Whether ``port`` is the simulator's in-memory bus (``mock://``): nothing is kept
    after the run."""
    return port_spec(port).in_memory


def is_simulated(port: str) -> bool:
    """Whether simulated servos answer on ``port`` (``mock://``, ``sim://``)."""
    return port_spec(port).simulated


def recovery_policy(args: argparse.Namespace) -> RecoveryPolicy:
    """The recovery policy the options ``--patience`` and ``--patience-tries`` configure
    (the library's defaults for what they do not give)."""
    given: dict[str, Any] = {}
    if getattr(args, "patience", None) is not None:
        given["patience_s"] = args.patience
    if getattr(args, "patience_tries", None) is not None:
        given["patience_tries"] = args.patience_tries
    return RecoveryPolicy(**given)


def open_controller(args: argparse.Namespace, **options):
    """A connected :class:`~servokin.controller.ArmController` for the command-line options;
    what the connect did or found that the user should know (a tripped watchdog cleared)
    goes to standard error."""
    options.setdefault("recovery", recovery_policy(args))
    controller = api.open_arm(args.port, args.arm, args.calibration, **options)
    say_notices(controller.notices)
    return controller


def say_notices(notices) -> None:
    """Each notice of a connect on standard error, one line each."""
    from .output import shown

    for notice in notices:
        print(f"servokin: {shown(notice, 1000)}", file=sys.stderr, flush=True)


def open_plain_bus(args: argparse.Namespace, protocol: str, baud: int, calibration=None,
                   arm=None):
    """A bus without a controller (scan, status): on ``mock://`` it holds the calibrated
    servos."""
    from ..buses.factory import open_bus

    # The calibration's models are what the servos should be; on another protocol than the
    # calibration's (scan --protocol all) nothing is known about what answers.
    calibrated = calibration is not None and calibration.protocol == protocol
    models = calibration.models if calibrated else None
    options: dict[str, Any] = {}
    port = args.port
    spec = port_spec(port)
    if calibrated and arm is not None:
        port, options = spec.start_at_rest(arm, calibration, {})
    if spec.in_memory and calibrated:
        if baud != calibration.baud:
            # The simulated servos run at the calibrated rate; at any other rate they are
            # silent, as real ones would be.
            options["sim_baud"] = calibration.baud
    elif spec.in_memory:
        models = {}  # a mock bus of another protocol than the arm's holds no servos
    bus = open_bus(port, protocol, baud=baud, models=models, **options)
    bus.port = str(args.port)   # as the user gave it, not with the start positions added
    return bus
