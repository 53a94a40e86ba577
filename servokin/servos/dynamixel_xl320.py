"""DYNAMIXEL XL-320: Protocol 2.0 framing with a control table of its own (closer to the AX
layout than to the X series).

Source: ROBOTIS e-Manual, "XL-320", Specifications and Control Table (EEPROM and RAM areas,
with their Min/Max columns), Control Mode (11): 1 wheel, 2 joint; Shutdown / Hardware Error
Status bits: 0 overload, 1 overheating, 2 input voltage. 1024 positions over 300 degrees (0.29
degree per unit), 512 the centre; Moving Speed 0.111 rpm per unit in joint mode (0..1023),
in wheel mode 0..2047 with bit 10 the direction (CW) and the magnitude in 0.1 % of the output.
No-load speed 114 rpm at 7.4 V. Baud Rate codes 0..3 (9600, 57600, 115200, 1 M), factory 3.
Model number 350; firmware byte 29 chosen (product and version specific).
"""

from __future__ import annotations

from .actuator import Actuator
from .registers import ModelSpec, table_rows

XL_320 = ModelSpec(
    name="XL-320", protocol="dxl2", family="xl320", model_number=350, firmware=29,
    byteorder="little", positions=1024, range_deg=300.0, center_tick=512, min_tick=0,
    max_tick=1023, velocity_unit_rpm=0.111, acceleration_unit_deg_s2=None, max_speed_rpm=114.0,
    nominal_voltage=7.4, eeprom_size=24, memory_size=53,
    baud_codes=((0, 9600), (1, 57600), (2, 115200), (3, 1_000_000)),
    fault_bits=(("overload", 0), ("overheating", 1), ("voltage", 2)),
    table=table_rows(
        ("Model_Number", 0, 2, "R", 350),
        ("Firmware_Version", 2, 1, "R", 29),
        ("ID", 3, 1, "RW", 1, {"minimum": 0, "maximum": 252}),
        ("Baud_Rate", 4, 1, "RW", 3, {"minimum": 0, "maximum": 3}),
        ("Return_Delay_Time", 5, 1, "RW", 250, {"minimum": 0, "maximum": 254, "unit": "us",
                                                  "scale": 2.0}),
        # datasheet: "CW Angle Limit" / "CCW Angle Limit"
        ("Min_Position_Limit", 6, 2, "RW", 0, {"minimum": 0, "maximum": 1023}),
        ("Max_Position_Limit", 8, 2, "RW", 1023, {"minimum": 0, "maximum": 1023}),
        # datasheet: "Control Mode": 1 wheel, 2 joint
        ("Operating_Mode", 11, 1, "RW", 2, {"minimum": 1, "maximum": 2}),
        ("Temperature_Limit", 12, 1, "RW", 65, {"minimum": 0, "maximum": 150, "unit": "C"}),
        ("Min_Voltage_Limit", 13, 1, "RW", 60, {"minimum": 50, "maximum": 250, "unit": "V",
                                                "scale": 0.1}),
        ("Max_Voltage_Limit", 14, 1, "RW", 90, {"minimum": 50, "maximum": 250, "unit": "V",
                                                "scale": 0.1}),
        ("Max_Torque", 15, 2, "RW", 1023, {"minimum": 0, "maximum": 1023}),
        ("Status_Return_Level", 17, 1, "RW", 2, {"minimum": 0, "maximum": 2}),
        ("Shutdown", 18, 1, "RW", 3, {"minimum": 0, "maximum": 7}),
        ("Torque_Enable", 24, 1, "RW", 0, {"minimum": 0, "maximum": 1}),
        # bits 0..2: red, green, blue
        ("LED", 25, 1, "RW", 0, {"minimum": 0, "maximum": 7}),
        ("Position_D_Gain", 27, 1, "RW", 0, {"minimum": 0, "maximum": 254}),
        ("Position_I_Gain", 28, 1, "RW", 0, {"minimum": 0, "maximum": 254}),
        ("Position_P_Gain", 29, 1, "RW", 32, {"minimum": 0, "maximum": 254}),
        ("Goal_Position", 30, 2, "RW", None, {"minimum": 0, "maximum": 1023}),
        ("Moving_Speed", 32, 2, "RW", 0, {"minimum": 0, "maximum": 2047, "unit": "rpm",
                                          "scale": 0.111}),
        # power-on value: Max_Torque
        ("Torque_Limit", 35, 2, "RW", 1023, {"minimum": 0, "maximum": 1023}),
        ("Present_Position", 37, 2, "R", None),
        # datasheet: "Present Speed"; bit 10 = direction (1 = CW, decreasing position)
        ("Present_Velocity", 39, 2, "R", 0, {"encoding": "sign-magnitude", "sign_bit": 10,
                                             "unit": "rpm", "scale": 0.111}),
        ("Present_Load", 41, 2, "R", 0, {"encoding": "sign-magnitude", "sign_bit": 10,
                                         "unit": "%", "scale": 0.1}),
        ("Present_Voltage", 45, 1, "R", None, {"unit": "V", "scale": 0.1}),
        ("Present_Temperature", 46, 1, "R", None, {"unit": "C"}),
        ("Registered_Instruction", 47, 1, "R", 0),
        ("Moving", 49, 1, "R", 0),
        ("Hardware_Error_Status", 50, 1, "R", 0),
        ("Punch", 51, 2, "RW", 32, {"minimum": 0, "maximum": 1023}),
    ),
    # e-Manual, XL-320, Specifications: stall torque 0.39 N m at 7.4 V, 1.1 A. Assumed: the
    # backlash (0.5 degree), the friction (4 % of the stall torque)
    actuator=Actuator(0.39, 1.1, 7.4, backlash_deg=0.5, friction_nm=0.016,
                      source="ROBOTIS e-Manual, XL-320, Specifications"),
    datasheet="ROBOTIS e-Manual, XL-320, Control Table")

MODELS = (XL_320,)
