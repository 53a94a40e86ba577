"""Feetech serial-bus servos: the STS/SMS family (STS3215 and its gear variants) and the SCS
family (SCS0009).

Sources: Feetech's memory tables ("SMS/STS series memory table" and "SCSCL series memory
table", published on Feetech's documentation site and in the ftservo wiki), Feetech's official
Python SDK (``sms_sts.py``, ``scscl.py``) for the sign bits, and LeRobot's
``motors/feetech/tables.py`` for model numbers read from real servos.

STS3215: little-endian (``SCS_END`` 0), sign-magnitude (Goal/Present Position and Speed bit 15,
Homing Offset bit 11, Present Load bit 10). Model number 777 (bytes 09 03 at addresses 3-4, as
LeRobot reads them from real units; other values are reported, so make a variant when yours
differs). Firmware: major 3 at address 0, minor at 1; the plain STS3215 answers 3.0, the named
variants 3.10 (the version LeRobot asks STS3215 owners to flash; 3.9 is also met).
Speed registers count steps/s (50 steps/s = 0.732 rpm), acceleration 100 steps/s^2 per unit.
No-load 45 rpm (0.222 s/60 deg at 7.4 V). Baud codes as in Feetech's table (LeRobot's table
differs from code 5 on). Default voltage limits 4.0..14.0 V are an assumption that covers both
the 7.4 V and the 12 V versions.

The STS3215 variants share the table and answer the same model number; they differ in gear
ratio, voltage and speed (Feetech's product list: C001 7.4 V 1/345, C018 12 V 1/345, C044
7.4 V 1/191, C046 7.4 V 1/147). The no-load speeds of C044 and C046 are the C001 figure scaled
by the gear ratio, an estimate, not a datasheet number.

SCS0009: big-endian (``SCS_END`` 1: the high byte at the lower address), potentiometer feedback
of 1024 positions over 300 degrees, no homing offset and no operating mode (both angle limits
0: PWM ("wheel") mode, driven by the duty at Goal_Time), Lock at 48. Model number 1284 (bytes 05 04, read
big-endian; LeRobot). The factory values of the items the SCSCL table leaves blank are
assumptions, marked below.
"""

from __future__ import annotations

import dataclasses

from .actuator import Actuator
from .registers import ModelSpec, table_rows, variant

# -- the STS3215's motor and loop, calibrated against a measurement ----------------------------
#
# Stall torque by version (Feetech's product list, as Feetech posted it in
# roboninecom/SO-ARM100-101-Parallel-Gripper issue 5): C001 19.5 kg cm at 7.4 V (1/345),
# C018 30 kg cm at 12 V (1/345), C044 22 kg cm at 7.4 V (1/191), C046 14 kg cm at 7.4 V
# (1/147); the plain STS3215 is taken as the C001. Stall current 2.7 A at 12 V
# (TheRobotStudio/SO-ARM100 issue 132, the ST3215 at 12 V); taken for every version at its
# rated voltage (not documented for the others).
#
# Calibrated against TheRobotStudio/SO-ARM100 issue 134 (an STS3215 at 12 V, so the C018
# figures): 1.5 kg on a 10 cm lever at 45 degrees, 1.5 * 9.80665 * 0.1 * sin 45 = 1.04 N m,
# held 20-30 encoder ticks off the goal; about 1 degree of free play; +15 C after 10 min at
# that load. Feetech documents no scale of its P coefficient, so:
# * the loop's stiffness: the middle of that range, 25 ticks, less the 1-tick dead zone, is
#   1.04 N m / 24 = 0.0433 N m per tick; with 2.942 N m of stall torque at 12 V and the
#   factory P = 32 that is a duty of 4.60e-4 per tick per unit of P. (Rhoban's BAM measured
#   0.166 per radian per unit of P on an oscilloscope, 2.55e-4 per tick: with the datasheet's
#   stall torque that would hold the load 44 ticks off, outside what issue 134 measured; the
#   measurement wins here.)
# * the spread of 20-30 ticks is the static friction of the gearbox, which depends on the
#   side the shaft came from: +-5 ticks, 0.22 N m at that load. Without load a servo stops
#   within about a tick of its goal (0.04 N m at 12 V), so the friction is taken as
#   0.04 N m + 0.17 of the load torque (the load-dependent friction of BAM's models).
#   (BAM's fit of the 12 V servo, params/feetech_sts3215_12V/m1.json, has 0.196 N m.)
# * backlash 1 degree (the datasheet says <= 0.5).
# * heating: 1.04 N m at 12 V draws 0.95 A, 4.1 W in the winding (R = 12 V / 2.7 A); +15 C in
#   600 s with a thermal time of 300 s (assumed) gives 4.3 K/W.
_STS3215_SOURCE = ("Feetech product list (stall torque); calibrated against "
                   "TheRobotStudio/SO-ARM100 issue 134")
_STS_DUTY_PER_GAIN_TICK = 4.60e-4


def _sts3215_actuator(stall_kg_cm: float, volts: float) -> Actuator:
    return Actuator(stall_kg_cm * 0.0980665, 2.7, volts, backlash_deg=1.0,
                    friction_nm=0.04, friction_per_nm=0.17, thermal_k_per_w=4.3,
                    thermal_time_s=300.0, duty_per_gain_tick=_STS_DUTY_PER_GAIN_TICK,
                    source=_STS3215_SOURCE)

_FEETECH_BAUD = ((0, 1_000_000), (1, 500_000), (2, 250_000), (3, 128_000), (4, 115200),
                 (5, 76800), (6, 57600), (7, 38400))
# Servo status (65) / the status byte of every reply; bits 4, 6, 7 unused.
_FEETECH_FAULTS = (("voltage", 0), ("sensor", 1), ("overheating", 2), ("overcurrent", 3),
                   ("overload", 5))

STS3215 = ModelSpec(
    name="STS3215", protocol="feetech", family="sts", model_number=777, firmware=3, byteorder="little",
    positions=4096, range_deg=360.0, center_tick=2048, min_tick=0, max_tick=4095,
    velocity_unit_rpm=60.0 / 4096.0, acceleration_unit_deg_s2=100.0 * 360.0 / 4096.0,
    max_speed_rpm=45.0, nominal_voltage=7.4, eeprom_size=40, memory_size=87,
    baud_codes=_FEETECH_BAUD, fault_bits=_FEETECH_FAULTS,
    table=table_rows(
        # datasheet: firmware main / sub version
        ("Firmware_Version", 0, 1, "R", 3),
        ("Firmware_Minor", 1, 1, "R", 0),
        # datasheet: "END" (0 on little-endian parts)
        ("Byte_Order", 2, 1, "R", 0),
        ("Model_Number", 3, 2, "R", 777),
        ("ID", 5, 1, "RW", 1, {"minimum": 0, "maximum": 253}),
        ("Baud_Rate", 6, 1, "RW", 0, {"minimum": 0, "maximum": 7}),
        # LeRobot/SMS: return delay (2 us units); the STS table calls it reserved. Feetech's
        # own SMS/STS memory table (ftservo-wiki, "SMS / STS Memory Table") lists no address 7
        # and so no factory value; LeRobot's FeetechMotorsBus.configure_motors says 250
        # (500 us) and writes 0. Kept at 0 until a Feetech document or a servo says otherwise.
        ("Return_Delay_Time", 7, 1, "RW", 0, {"minimum": 0, "maximum": 254, "unit": "us",
                                                "scale": 2.0}),
        # datasheet: "response status level"; 0 = only Read and Ping are answered
        ("Status_Return_Level", 8, 1, "RW", 1, {"minimum": 0, "maximum": 1}),
        # datasheet: "min / max angle limit"
        ("Min_Position_Limit", 9, 2, "RW", 0, {"minimum": 0, "maximum": 4094}),
        ("Max_Position_Limit", 11, 2, "RW", 4095, {"minimum": 1, "maximum": 4095}),
        ("Temperature_Limit", 13, 1, "RW", 70, {"minimum": 0, "maximum": 100, "unit": "C"}),
        ("Max_Voltage_Limit", 14, 1, "RW", 140, {"minimum": 0, "maximum": 254, "unit": "V",
                                                "scale": 0.1}),
        ("Min_Voltage_Limit", 15, 1, "RW", 40, {"minimum": 0, "maximum": 254, "unit": "V",
                                                "scale": 0.1}),
        ("Max_Torque", 16, 2, "RW", 1000, {"minimum": 0, "maximum": 1000, "unit": "%",
                                           "scale": 0.1}),
        ("Phase", 18, 1, "RW", 0),
        # datasheet: "unload condition": which status bits cut the torque
        ("Shutdown", 19, 1, "RW", 44),
        ("Alarm_LED", 20, 1, "RW", 47),
        ("Position_P_Gain", 21, 1, "RW", 32),
        ("Position_D_Gain", 22, 1, "RW", 32),
        ("Position_I_Gain", 23, 1, "RW", 0),
        # 1 byte in Feetech's table, 2 in LeRobot's
        ("Minimum_Startup_Force", 24, 1, "RW", 16),
        ("CW_Dead_Zone", 26, 1, "RW", 1),
        ("CCW_Dead_Zone", 27, 1, "RW", 1),
        ("Protection_Current", 28, 2, "RW", 511, {"unit": "mA", "scale": 6.5}),
        ("Angular_Resolution", 30, 1, "RW", 1),
        ("Homing_Offset", 31, 2, "RW", 0, {"encoding": "sign-magnitude", "sign_bit": 11,
                                           "minimum": -2047, "maximum": 2047}),
        ("Operating_Mode", 33, 1, "RW", 0, {"minimum": 0, "maximum": 3}),
        ("Protective_Torque", 34, 1, "RW", 20),
        ("Protection_Time", 35, 1, "RW", 200),
        ("Overload_Torque", 36, 1, "RW", 80),
        ("Velocity_P_Gain", 37, 1, "RW", 10),
        ("Over_Current_Protection_Time", 38, 1, "RW", 200),
        ("Velocity_I_Gain", 39, 1, "RW", 10),
        # 0 off, 1 on, 2 damping, 128 = make the present position read 2048
        ("Torque_Enable", 40, 1, "RW", 0, {"choices": (0, 1, 2, 128)}),
        # 0 = maximum acceleration
        ("Acceleration", 41, 1, "RW", 0, {"minimum": 0, "maximum": 254}),
        ("Goal_Position", 42, 2, "RW", None, {"encoding": "sign-magnitude", "sign_bit": 15}),
        # SDK and LeRobot: "goal time"; Feetech table: PWM open-loop value (bit 10 sign)
        ("Goal_Time", 44, 2, "RW", 0),
        # datasheet: "goal speed", steps/s, 0 = maximum
        ("Goal_Speed", 46, 2, "RW", 0, {"encoding": "sign-magnitude", "sign_bit": 15,
                                        "unit": "step/s"}),
        ("Torque_Limit", 48, 2, "RW", 1000, {"minimum": 0, "maximum": 1000, "unit": "%",
                                             "scale": 0.1}),
        # 0 = EEPROM writes persist over power-off, 1 = they do not
        ("Lock", 55, 1, "RW", 1, {"minimum": 0, "maximum": 1}),
        ("Present_Position", 56, 2, "R", None, {"encoding": "sign-magnitude", "sign_bit": 15}),
        # datasheet: "present speed"
        ("Present_Velocity", 58, 2, "R", 0, {"encoding": "sign-magnitude", "sign_bit": 15,
                                             "unit": "step/s"}),
        ("Present_Load", 60, 2, "R", 0, {"encoding": "sign-magnitude", "sign_bit": 10,
                                         "unit": "%", "scale": 0.1}),
        ("Present_Voltage", 62, 1, "R", None, {"unit": "V", "scale": 0.1}),
        ("Present_Temperature", 63, 1, "R", None, {"unit": "C"}),
        # datasheet: "async write flag"
        ("Registered_Instruction", 64, 1, "R", 0),
        # datasheet: "servo status" (the same bits as every reply's status byte)
        ("Hardware_Error_Status", 65, 1, "R", 0),
        ("Moving", 66, 1, "R", 0),
        ("Present_Current", 69, 2, "R", 0, {"encoding": "sign-magnitude", "sign_bit": 15,
                                            "unit": "mA", "scale": 6.5}),
    ),
    actuator=_sts3215_actuator(19.5, 7.4),
    datasheet="Feetech SMS/STS series memory table")


def _sts3215_variant(name: str, **changes) -> ModelSpec:
    """STS3215's table with firmware 3.10, as shipped units of the named versions report."""
    table = tuple(dataclasses.replace(reg, default=10) if reg.name == "Firmware_Minor" else reg
                  for reg in STS3215.table)
    return variant(STS3215, name=name, table=table, **changes)


STS3215_C001 = _sts3215_variant("STS3215-C001")
STS3215_C018 = _sts3215_variant("STS3215-C018", nominal_voltage=12.0,
                                actuator=_sts3215_actuator(30.0, 12.0))
STS3215_C044 = _sts3215_variant("STS3215-C044", max_speed_rpm=45.0 * 345 / 191,
                                actuator=_sts3215_actuator(22.0, 7.4))
STS3215_C046 = _sts3215_variant("STS3215-C046", max_speed_rpm=45.0 * 345 / 147,
                                actuator=_sts3215_actuator(14.0, 7.4))

_SM15 = {"encoding": "sign-magnitude", "sign_bit": 15}

SCS0009 = ModelSpec(
    name="SCS0009", protocol="feetech", family="scs", model_number=1284, firmware=3,
    byteorder="big", positions=1024, range_deg=300.0, center_tick=512, min_tick=0,
    max_tick=1023,
    # speed registers in position steps per second (an assumption, as on STS)
    velocity_unit_rpm=60.0 / 1228.8, acceleration_unit_deg_s2=None,
    # 0.1 s/60 deg at 6 V (Feetech product page)
    max_speed_rpm=100.0, nominal_voltage=6.0, eeprom_size=40, memory_size=84,
    baud_codes=_FEETECH_BAUD, fault_bits=_FEETECH_FAULTS,
    table=table_rows(
        ("Firmware_Version", 0, 1, "R", 3),
        ("Firmware_Minor", 1, 1, "R", 0),
        # datasheet: "END" (1 on big-endian parts)
        ("Byte_Order", 2, 1, "R", 1),
        ("Model_Number", 3, 2, "R", 1284),
        ("ID", 5, 1, "RW", 1, {"minimum": 0, "maximum": 253}),
        ("Baud_Rate", 6, 1, "RW", 0, {"minimum": 0, "maximum": 7}),
        ("Return_Delay_Time", 7, 1, "RW", 0, {"minimum": 0, "maximum": 254, "unit": "us",
                                                "scale": 2.0}),
        ("Status_Return_Level", 8, 1, "RW", 1, {"minimum": 0, "maximum": 1}),
        ("Min_Position_Limit", 9, 2, "RW", 0, {"minimum": 0, "maximum": 1023}),
        ("Max_Position_Limit", 11, 2, "RW", 1023, {"minimum": 0, "maximum": 1023}),
        # factory values of the next three: assumed
        ("Temperature_Limit", 13, 1, "RW", 70, {"minimum": 0, "maximum": 100, "unit": "C"}),
        ("Max_Voltage_Limit", 14, 1, "RW", 80, {"minimum": 0, "maximum": 254, "unit": "V",
                                               "scale": 0.1}),
        ("Min_Voltage_Limit", 15, 1, "RW", 40, {"minimum": 0, "maximum": 254, "unit": "V",
                                               "scale": 0.1}),
        ("Max_Torque", 16, 2, "RW", 1000, {"minimum": 0, "maximum": 1000, "unit": "%",
                                           "scale": 0.1}),
        ("Phase", 18, 1, "RW", 0),
        ("Shutdown", 19, 1, "RW", 44),
        ("Alarm_LED", 20, 1, "RW", 47),
        ("Position_P_Gain", 21, 1, "RW", 15),
        ("Position_D_Gain", 22, 1, "RW", 0),
        ("Position_I_Gain", 23, 1, "RW", 0),
        ("Minimum_Startup_Force", 24, 2, "RW", 0),
        ("CW_Dead_Zone", 26, 1, "RW", 1),
        ("CCW_Dead_Zone", 27, 1, "RW", 1),
        ("Protective_Torque", 37, 1, "RW", 20),
        ("Protection_Time", 38, 1, "RW", 200),
        ("Torque_Enable", 40, 1, "RW", 0, {"minimum": 0, "maximum": 1}),
        ("Acceleration", 41, 1, "RW", 0),
        ("Goal_Position", 42, 2, "RW", None, {"minimum": 0, "maximum": 1023}),
        # datasheet: "running time"; in PWM mode (both angle limits 0) the open-loop duty,
        # bits 0..9 in 0.1 %, bit 10 the direction (Feetech SCSCL WritePWM)
        ("Goal_Time", 44, 2, "RW", 0),
        # steps/s, 0 = maximum; bit 15 a direction bit (as the official scscl.py writes it)
        ("Goal_Speed", 46, 2, "RW", 0, _SM15),
        ("Lock", 48, 1, "RW", 1, {"minimum": 0, "maximum": 1}),
        ("Present_Position", 56, 2, "R", None),
        ("Present_Velocity", 58, 2, "R", 0, {**_SM15, "unit": "step/s"}),
        ("Present_Load", 60, 2, "R", 0, {"encoding": "sign-magnitude", "sign_bit": 10,
                                         "unit": "%", "scale": 0.1}),
        ("Present_Voltage", 62, 1, "R", None, {"unit": "V", "scale": 0.1}),
        ("Present_Temperature", 63, 1, "R", None, {"unit": "C"}),
        ("Registered_Instruction", 64, 1, "R", 0),
        ("Hardware_Error_Status", 65, 1, "R", 0),
        ("Moving", 66, 1, "R", 0),
    ),
    # 2.3 kg cm at 6 V (Feetech product page). Assumed: the stall current (1 A), the loop's
    # scale (the STS3215's duty per degree of error, per SCS tick of 0.29 degree), the
    # backlash and friction
    actuator=Actuator(2.3 * 0.0980665, 1.0, 6.0, backlash_deg=1.0, friction_nm=0.01,
                      duty_per_gain_tick=_STS_DUTY_PER_GAIN_TICK * 4096 / 1228.8,
                      source="Feetech product page, SCS0009 (stall torque)"),
    datasheet="Feetech SCSCL series memory table")

MODELS = (STS3215, STS3215_C001, STS3215_C018, STS3215_C044, STS3215_C046, SCS0009)
