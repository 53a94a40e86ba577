"""servokin: kinematics and a safe controller for hobby serial-bus servo arms.

    from servokin import open_arm

    with open_arm("mock://") as arm:              # the shipped thesis arm, simulated
        report = arm.move_to((2.0, 5.5, 2.0))     # inverse kinematics -> servo goals
        print(report.reached, report.achieved, arm.present_deg())

The public names are in ``__all__``. ``import servokin`` is cheap: each name is imported when
it is first used (PEP 562), so importing the package loads neither numpy, Qt, Textual, rich
nor a servo SDK, and opens no port.
"""

__version__ = "0.1.0"

# name -> the module that defines it (a module of its own when the name is the module's).
_EXPORTS = {
    "open_arm": "servokin.api",
    "load_arm_and_calibration": "servokin.api",
    "calibration_for_arm": "servokin.api",
    "ArmController": "servokin.controller",
    "MoveReport": "servokin.controller",
    "Sample": "servokin.controller",
    "StreamStep": "servokin.controller",
    "Arm": "servokin.kinematics",
    "load_arm": "servokin.kinematics",
    "solve": "servokin.kinematics",
    "SolveResult": "servokin.kinematics",
    "SOLVERS": "servokin.kinematics",
    "Calibration": "servokin.calibration",
    "load_calibration": "servokin.calibration",
    "save_calibration": "servokin.calibration",
    "Bus": "servokin.buses.interface",
    "open_bus": "servokin.buses.factory",
    "ServokinError": "servokin.errors",
    "errors": None,
}

__all__ = sorted(_EXPORTS) + ["__version__"]


def __getattr__(name: str):
    if name not in _EXPORTS:
        raise AttributeError(f"module 'servokin' has no attribute {name!r}")
    import importlib    # here, not at the top: importing the package stays this one module

    module_name = _EXPORTS[name]
    if module_name is None:
        value = importlib.import_module(f"servokin.{name}")
    else:
        value = getattr(importlib.import_module(module_name), name)
    globals()[name] = value     # found once; later look-ups do not come here
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
