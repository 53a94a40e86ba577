"""DYNAMIXEL Protocol 1.0 servos of the AX family: AX-12A.

Source: ROBOTIS e-Manual, "AX-12/AX-12A/AX-12W", Control Table (EEPROM and RAM areas) and
"Protocol 1.0" (the status error flags). No torque lock on the EEPROM: the Lock item (47) locks
it until the next power cycle. CW/CCW Angle Limit both 0 is wheel mode.
"""

from __future__ import annotations

from .actuator import Actuator
from .registers import ModelSpec, table_rows

# Model number 12. 1024 positions over 300 degrees, 512 = centre. Speed unit 0.111 rpm;
# no-load 59 rpm at 12 V. Baud: any value n gives 2,000,000 / (n + 1) bps; the documented codes
# are listed. Firmware byte 24 chosen.
AX_12A = ModelSpec(
    name="AX-12A", protocol="dxl1", family="ax", model_number=12, firmware=24, byteorder="little",
    positions=1024, range_deg=300.0, center_tick=512, min_tick=0, max_tick=1023,
    velocity_unit_rpm=0.111, acceleration_unit_deg_s2=None, max_speed_rpm=59.0,
    nominal_voltage=12.0, eeprom_size=24, memory_size=50,
    baud_codes=((1, 1_000_000), (3, 500_000), (4, 400_000), (7, 250_000), (9, 200_000),
                (16, 115200), (34, 57600), (103, 19200), (207, 9600)),
    # The status packet's error flags (there is no error register on AX).
    fault_bits=(("voltage", 0), ("angle", 1), ("overheating", 2), ("range", 3),
                ("checksum", 4), ("overload", 5), ("instruction", 6)),
    table=table_rows(
        ("Model_Number", 0, 2, "R", 12),
        ("Firmware_Version", 2, 1, "R", 24),
        ("ID", 3, 1, "RW", 1, {"minimum": 0, "maximum": 253}),
        ("Baud_Rate", 4, 1, "RW", 1, {"minimum": 0, "maximum": 254}),
        ("Return_Delay_Time", 5, 1, "RW", 250, {"minimum": 0, "maximum": 254, "unit": "us",
                                                  "scale": 2.0}),
        # datasheet: "CW Angle Limit" / "CCW Angle Limit" (both 0: wheel mode)
        ("Min_Position_Limit", 6, 2, "RW", 0, {"minimum": 0, "maximum": 1023}),
        ("Max_Position_Limit", 8, 2, "RW", 1023, {"minimum": 0, "maximum": 1023}),
        ("Temperature_Limit", 11, 1, "RW", 70, {"minimum": 0, "maximum": 99, "unit": "C"}),
        ("Min_Voltage_Limit", 12, 1, "RW", 60, {"minimum": 50, "maximum": 160, "unit": "V",
                                                "scale": 0.1}),
        ("Max_Voltage_Limit", 13, 1, "RW", 140, {"minimum": 50, "maximum": 160, "unit": "V",
                                                 "scale": 0.1}),
        ("Max_Torque", 14, 2, "RW", 1023, {"minimum": 0, "maximum": 1023}),
        ("Status_Return_Level", 16, 1, "RW", 2, {"minimum": 0, "maximum": 2}),
        ("Alarm_LED", 17, 1, "RW", 36, {"minimum": 0, "maximum": 127}),
        # datasheet: "Shutdown" (called "Alarm Shutdown" in older manuals)
        ("Shutdown", 18, 1, "RW", 36, {"minimum": 0, "maximum": 127}),
        ("Torque_Enable", 24, 1, "RW", 0, {"minimum": 0, "maximum": 1}),
        ("LED", 25, 1, "RW", 0, {"minimum": 0, "maximum": 1}),
        ("CW_Compliance_Margin", 26, 1, "RW", 1),
        ("CCW_Compliance_Margin", 27, 1, "RW", 1),
        ("CW_Compliance_Slope", 28, 1, "RW", 32),
        ("CCW_Compliance_Slope", 29, 1, "RW", 32),
        ("Goal_Position", 30, 2, "RW", None, {"minimum": 0, "maximum": 1023}),
        # 0 = the motor's maximum speed without speed control; 0.111 rpm per unit
        ("Moving_Speed", 32, 2, "RW", 0, {"minimum": 0, "maximum": 1023, "unit": "rpm",
                                          "scale": 0.111}),
        ("Torque_Limit", 34, 2, "RW", 1023, {"minimum": 0, "maximum": 1023}),
        ("Present_Position", 36, 2, "R", None),
        # datasheet: "Present Speed"; bit 10 = direction (1 = CW, i.e. decreasing position)
        ("Present_Velocity", 38, 2, "R", 0, {"encoding": "sign-magnitude", "sign_bit": 10,
                                             "unit": "rpm", "scale": 0.111}),
        ("Present_Load", 40, 2, "R", 0, {"encoding": "sign-magnitude", "sign_bit": 10,
                                         "unit": "%", "scale": 0.1}),
        ("Present_Voltage", 42, 1, "R", None, {"unit": "V", "scale": 0.1}),
        ("Present_Temperature", 43, 1, "R", None, {"unit": "C"}),
        # datasheet: "Registered"
        ("Registered_Instruction", 44, 1, "R", 0),
        ("Moving", 46, 1, "R", 0),
        ("Lock", 47, 1, "RW", 0, {"minimum": 0, "maximum": 1}),
        ("Punch", 48, 2, "RW", 32, {"minimum": 32, "maximum": 1023}),
    ),
    # e-Manual, AX-12A, Specifications: stall torque 1.5 N m at 12 V, 1.5 A. Assumed: the
    # backlash (0.5 degree), the friction (4 % of the stall torque, as the X series here)
    actuator=Actuator(1.5, 1.5, 12.0, backlash_deg=0.5, friction_nm=0.06,
                      source="ROBOTIS e-Manual, AX-12A, Specifications"),
    datasheet="ROBOTIS e-Manual, AX-12A, Control Table")

MODELS = (AX_12A,)
