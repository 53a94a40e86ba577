"""servokin: kinematics and a safe controller for hobby serial-bus servo arms.

``import servokin`` is cheap: it imports neither Qt nor a servo SDK and opens no port.
"""

__version__ = "0.1.0"
