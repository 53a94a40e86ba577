"""Servo buses: control-table data (``tables``), opening ports by URL (``ports``), and the
per-vendor drivers.

Importing this package is cheap on purpose: it imports neither a vendor SDK nor pyserial.
Import the submodule you need (``from servokin.buses import tables``).
"""
