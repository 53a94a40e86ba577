"""DYNAMIXEL Protocol 2.0 servos with the X-series control table: XL430-W250, XL330-M288,
XL330-M077, XM430-W350, XM540-W270, and MX-28 / MX-64 running the Protocol 2.0 firmware (the
same layout).

Sources, by model (ROBOTIS e-Manual, product page, "Control Table of EEPROM Area" and "Control
Table of RAM Area"; the addresses also match the ROBOTIS control-table files shipped in
``dynamixel_easy_sdk/control_table/*.model``):

* XL430-W250: e-Manual "XL430-W250" (firmware 45 and later table). No-load speed 57 rpm at
  11.1 V (Specifications).
* XL330-M288 / XL330-M077: e-Manual "XL330-M288-T" / "XL330-M077-T" (firmware 52 table:
  Indirect Data 1 at 208; the older ``xl330_*.model`` files list 224). No-load speeds 103 rpm
  and 383 rpm at 5.0 V.
* XM430-W350: e-Manual "XM430-W350" (Current Limit 1193 x 2.69 mA; no-load 46 rpm at 12 V).
* XM540-W270: e-Manual "XM540-W270-T/R" (model number 1120; Current Limit 2047 x 2.69 mA;
  Velocity Limit 128; Drive Mode 0..5; External Port Mode 1-3 at 56-58 and External Port
  Data 1-3 at 152-156, held but not acted on; no-load 30 rpm at 12 V, 10.6 N.m stall).
* MX-28(2.0), MX-64(2.0): e-Manual "MX-28(2.0)", "MX-64(2.0)" (Acceleration Limit at 40, no
  Startup Configuration; MX-64 has current control, 3.36 mA per unit; no-load 55 and 63 rpm at
  12 V).

All: 4096 pulses per turn (0.088 degree), 2048 the centre, velocity 0.229 rpm per unit,
profile acceleration 214.577 rev/min^2 per unit, EEPROM 0..63 locked while the torque is on.
The firmware byte a servo reports is product and version specific; the values chosen here
are recent versions and can be changed with :func:`servokin.servos.variant`.
"""

from __future__ import annotations

from .actuator import Actuator
from .registers import ModelSpec, table_rows

# Stall torque and current (e-Manual, "Specifications" of each model and the X series
# compatibility tables). Not in the e-Manual, and assumed: the friction at the output, 4 % of
# the stall torque as Rhoban's BAM identified on an XL330 (params/xl330/m1.json,
# friction_base 0.021 N m of 0.52), where no fit of the model's own exists; the backlash,
# 0.25 degree (ROBOTIS gives 0.33 degree for the MX-28); the thermal figures; the overload
# time (the e-Manual says only "persistent load that exceeds maximum output").
_X_SOURCE = "ROBOTIS e-Manual, Specifications (stall torque and current)"

_S = {"encoding": "signed"}

# Baud Rate (8) codes of the X series and MX(2.0).
_BAUD = ((0, 9600), (1, 57600), (2, 115200), (3, 1_000_000), (4, 2_000_000), (5, 3_000_000),
         (6, 4_000_000), (7, 4_500_000))


def _indirect(count: int, address_start: int, data_start: int, first: int = 1, *,
              highest: int) -> tuple:
    """Indirect Address N (2 bytes, default: its own Indirect Data N) and Indirect Data N
    (1 byte); an address may point at any RAM item from 64 up to ``highest``."""
    rows: list[tuple] = []
    for i in range(count):
        rows.append((f"Indirect_Address_{first + i}", address_start + 2 * i, 2, "RW",
                     data_start + i, {"minimum": 64, "maximum": highest}))
    for i in range(count):
        rows.append((f"Indirect_Data_{first + i}", data_start + i, 1, "RW", 0))
    return tuple(rows)


_INDIRECT_56 = (_indirect(28, 168, 224, highest=661)
                + _indirect(28, 578, 634, first=29, highest=661))
_INDIRECT_20 = _indirect(20, 168, 208, highest=227)


def _x_series(*, name: str, model_number: int, firmware: int, baud_max: int, drive_max: int,
              modes: tuple[int, ...], protocol_type: tuple[int, int], temp_limit: int,
              voltage: tuple[int, int, int, int], velocity_limit: tuple[int, int],
              shutdown: int, gains: tuple[int, ...], current: tuple[int, float] | None,
              extra: tuple = (), indirect: tuple = (), memory_size: int,
              max_speed_rpm: float, nominal_voltage: float, datasheet: str,
              startup_configuration: bool = True, backup_ready: bool = True,
              actuator: Actuator | None = None) -> ModelSpec:
    """One X-series table. ``current`` is (Current Limit default and maximum, mA per unit)
    for models with current control (Current Limit 38, Goal Current 102, Present Current 126),
    None for those that report Present Load (126) instead."""
    max_v, min_v, v_low, v_high = voltage
    vel_default, vel_max = velocity_limit
    vi, vp, pd, pi, pp = gains
    current_rows: tuple = ()
    goal_current: tuple = ()
    if current is not None:
        current_max, ma_per_unit = current
        current_rows = (("Current_Limit", 38, 2, "RW", current_max,
                         {"minimum": 0, "maximum": current_max, "unit": "mA",
                          "scale": ma_per_unit}),)
        goal_current = (("Goal_Current", 102, 2, "RW", current_max,
                         {**_S, "minimum": -current_max, "maximum": current_max, "unit": "mA",
                          "scale": ma_per_unit}),)
        present_126 = ("Present_Current", 126, 2, "R", 0, {**_S, "unit": "mA",
                                                           "scale": ma_per_unit})
    else:
        present_126 = ("Present_Load", 126, 2, "R", 0, {**_S, "unit": "%", "scale": 0.1})
    rows = (
        ("Model_Number", 0, 2, "R", model_number),
        ("Model_Information", 2, 4, "R", 0),
        ("Firmware_Version", 6, 1, "R", firmware),
        ("ID", 7, 1, "RW", 1, {"minimum": 0, "maximum": 252}),
        ("Baud_Rate", 8, 1, "RW", 1, {"minimum": 0, "maximum": baud_max}),
        ("Return_Delay_Time", 9, 1, "RW", 250, {"minimum": 0, "maximum": 254, "unit": "us",
                                                  "scale": 2.0}),
        ("Drive_Mode", 10, 1, "RW", 0, {"minimum": 0, "maximum": drive_max}),
        ("Operating_Mode", 11, 1, "RW", 3, {"choices": modes}),
        ("Secondary_ID", 12, 1, "RW", 255, {"minimum": 0, "maximum": 255}),
        ("Protocol_Type", 13, 1, "RW", 2, {"minimum": protocol_type[0],
                                           "maximum": protocol_type[1]}),
        ("Homing_Offset", 20, 4, "RW", 0, {**_S, "minimum": -1_044_479, "maximum": 1_044_479}),
        ("Moving_Threshold", 24, 4, "RW", 10, {"minimum": 0, "maximum": 1023}),
        ("Temperature_Limit", 31, 1, "RW", temp_limit, {"minimum": 0, "maximum": 100,
                                                          "unit": "C"}),
        ("Max_Voltage_Limit", 32, 2, "RW", max_v, {"minimum": v_low, "maximum": v_high,
                                                    "unit": "V", "scale": 0.1}),
        ("Min_Voltage_Limit", 34, 2, "RW", min_v, {"minimum": v_low, "maximum": v_high,
                                                    "unit": "V", "scale": 0.1}),
        ("PWM_Limit", 36, 2, "RW", 885, {"minimum": 0, "maximum": 885}),
        *current_rows,
        *extra,
        ("Velocity_Limit", 44, 4, "RW", vel_default, {"minimum": 0, "maximum": vel_max}),
        ("Max_Position_Limit", 48, 4, "RW", 4095, {"minimum": 0, "maximum": 4095}),
        ("Min_Position_Limit", 52, 4, "RW", 0, {"minimum": 0, "maximum": 4095}),
        *((("Startup_Configuration", 60, 1, "RW", 0, {"minimum": 0, "maximum": 3}),)
          if startup_configuration else ()),
        ("Shutdown", 63, 1, "RW", shutdown),
        ("Torque_Enable", 64, 1, "RW", 0, {"minimum": 0, "maximum": 1}),
        ("LED", 65, 1, "RW", 0, {"minimum": 0, "maximum": 1}),
        ("Status_Return_Level", 68, 1, "RW", 2, {"minimum": 0, "maximum": 2}),
        ("Registered_Instruction", 69, 1, "R", 0),
        ("Hardware_Error_Status", 70, 1, "R", 0),
        ("Velocity_I_Gain", 76, 2, "RW", vi, {"minimum": 0, "maximum": 16383}),
        ("Velocity_P_Gain", 78, 2, "RW", vp, {"minimum": 0, "maximum": 16383}),
        ("Position_D_Gain", 80, 2, "RW", pd, {"minimum": 0, "maximum": 16383}),
        ("Position_I_Gain", 82, 2, "RW", pi, {"minimum": 0, "maximum": 16383}),
        ("Position_P_Gain", 84, 2, "RW", pp, {"minimum": 0, "maximum": 16383}),
        ("Feedforward_2nd_Gain", 88, 2, "RW", 0, {"minimum": 0, "maximum": 16383}),
        ("Feedforward_1st_Gain", 90, 2, "RW", 0, {"minimum": 0, "maximum": 16383}),
        # 1..127 x 20 ms, 0 = off; the servo sets -1 when it expired (Bus Watchdog Error)
        ("Bus_Watchdog", 98, 1, "RW", 0, {"encoding": "signed", "minimum": -1, "maximum": 127,
                                          "unit": "ms", "scale": 20.0}),
        ("Goal_PWM", 100, 2, "RW", 885, {**_S, "minimum": -885, "maximum": 885}),
        *goal_current,
        ("Goal_Velocity", 104, 4, "RW", 0, {**_S, "minimum": -vel_max, "maximum": vel_max,
                                            "unit": "rpm", "scale": 0.229}),
        ("Profile_Acceleration", 108, 4, "RW", 0, {"minimum": 0, "maximum": 32767}),
        ("Profile_Velocity", 112, 4, "RW", 0, {"minimum": 0, "maximum": 32767,
                                               "unit": "rpm", "scale": 0.229}),
        # Range in position mode: Min..Max_Position_Limit (checked by whoever writes);
        # extended position mode: +-256 turns.
        ("Goal_Position", 116, 4, "RW", None, {**_S, "minimum": -1_048_575,
                                               "maximum": 1_048_575}),
        ("Realtime_Tick", 120, 2, "R", 0, {"unit": "ms"}),
        ("Moving", 122, 1, "R", 0),
        ("Moving_Status", 123, 1, "R", 0),
        ("Present_PWM", 124, 2, "R", 0, _S),
        present_126,
        ("Present_Velocity", 128, 4, "R", 0, {**_S, "unit": "rpm", "scale": 0.229}),
        ("Present_Position", 132, 4, "R", None, _S),
        ("Velocity_Trajectory", 136, 4, "R", 0, _S),
        ("Position_Trajectory", 140, 4, "R", 0, _S),
        # datasheet: "Present Input Voltage"
        ("Present_Voltage", 144, 2, "R", None, {"unit": "V", "scale": 0.1}),
        ("Present_Temperature", 146, 1, "R", None, {"unit": "C"}),
        *((("Backup_Ready", 147, 1, "R", 0),) if backup_ready else ()),
        *indirect,
    )
    return ModelSpec(
        name=name, protocol="dxl2", family="x", model_number=model_number, firmware=firmware,
        byteorder="little", positions=4096, range_deg=360.0, center_tick=2048, min_tick=0,
        max_tick=4095, velocity_unit_rpm=0.229,
        acceleration_unit_deg_s2=214.577 * 360.0 / 3600.0,
        max_speed_rpm=max_speed_rpm, nominal_voltage=nominal_voltage,
        eeprom_size=64, memory_size=memory_size,
        baud_codes=tuple((c, b) for c, b in _BAUD if c <= baud_max),
        # Hardware Error Status (70) bits; bits 1, 6, 7 unused.
        fault_bits=(("voltage", 0), ("overheating", 2), ("encoder", 3), ("shock", 4),
                    ("overload", 5)),
        table=table_rows(*rows), datasheet=datasheet, actuator=actuator)


# Model number 1060; firmware byte 46 chosen.
XL430_W250 = _x_series(
    name="XL430-W250", model_number=1060, firmware=46, baud_max=7, drive_max=13,
    modes=(1, 3, 4, 16), protocol_type=(1, 2), temp_limit=72, voltage=(140, 60, 60, 140),
    velocity_limit=(265, 1023), shutdown=0x34, gains=(1000, 100, 4000, 0, 640),
    current=None, indirect=_INDIRECT_56,
    memory_size=662, max_speed_rpm=57.0, nominal_voltage=11.1,
    # 1.4 N m at 11.1 V, 1.3 A
    actuator=Actuator(1.4, 1.3, 11.1, backlash_deg=0.25, friction_nm=0.056,
                      source=_X_SOURCE),
    datasheet="ROBOTIS e-Manual, XL430-W250, Control Table")

# Model number 1200; firmware byte 52 chosen.
XL330_M288 = _x_series(
    name="XL330-M288", model_number=1200, firmware=52, baud_max=6, drive_max=5,
    modes=(0, 1, 3, 4, 5, 16), protocol_type=(2, 22), temp_limit=70, voltage=(70, 35, 31, 70),
    velocity_limit=(445, 2047), shutdown=0x35, gains=(1600, 180, 0, 0, 400),
    current=(1750, 1.0),
    extra=(("PWM_Slope", 62, 1, "RW", 140, {"minimum": 1, "maximum": 255}),),
    indirect=_INDIRECT_20,
    memory_size=228, max_speed_rpm=103.0, nominal_voltage=5.0,
    # 0.52 N m at 5.0 V, 1.47 A; friction: BAM's fit of an XL330
    actuator=Actuator(0.52, 1.47, 5.0, backlash_deg=0.25, friction_nm=0.021,
                      source=_X_SOURCE + "; friction: Rhoban BAM params/xl330/m1.json"),
    datasheet="ROBOTIS e-Manual, XL330-M288-T, Control Table")

# Model number 1190 (LeRobot's mock of a Koch arm also answers 1190 with firmware 50);
# Velocity Limit 1620, gains 400/40/0/400/400; firmware byte 52 chosen.
XL330_M077 = _x_series(
    name="XL330-M077", model_number=1190, firmware=52, baud_max=6, drive_max=5,
    modes=(0, 1, 3, 4, 5, 16), protocol_type=(2, 22), temp_limit=70, voltage=(70, 35, 31, 70),
    velocity_limit=(1620, 2047), shutdown=0x35, gains=(400, 40, 0, 400, 400),
    current=(1750, 1.0),
    extra=(("PWM_Slope", 62, 1, "RW", 140, {"minimum": 1, "maximum": 255}),),
    indirect=_INDIRECT_20,
    memory_size=228, max_speed_rpm=383.0, nominal_voltage=5.0,
    # 0.215 N m at 5.0 V, 1.47 A
    actuator=Actuator(0.215, 1.47, 5.0, backlash_deg=0.25, friction_nm=0.0086,
                      source=_X_SOURCE),
    datasheet="ROBOTIS e-Manual, XL330-M077-T, Control Table")

# Model number 1020; Velocity Limit 350 (as that table gives it); firmware byte 46 chosen.
XM430_W350 = _x_series(
    name="XM430-W350", model_number=1020, firmware=46, baud_max=7, drive_max=13,
    modes=(0, 1, 3, 4, 5, 16), protocol_type=(1, 2), temp_limit=80, voltage=(160, 95, 95, 160),
    velocity_limit=(350, 1023), shutdown=0x34, gains=(1920, 100, 0, 0, 800),
    current=(1193, 2.69), indirect=_INDIRECT_56,
    memory_size=662, max_speed_rpm=46.0, nominal_voltage=12.0,
    # 4.1 N m at 12.0 V, 2.3 A
    actuator=Actuator(4.1, 2.3, 12.0, backlash_deg=0.25, friction_nm=0.164,
                      source=_X_SOURCE),
    datasheet="ROBOTIS e-Manual, XM430-W350, Control Table")

# Model number 1120; firmware byte 46 chosen. The External Port items are kept so that they
# read and write as on the servo; what the pins do is not simulated.
XM540_W270 = _x_series(
    name="XM540-W270", model_number=1120, firmware=46, baud_max=7, drive_max=5,
    modes=(0, 1, 3, 4, 5, 16), protocol_type=(1, 2), temp_limit=80, voltage=(160, 95, 95, 160),
    velocity_limit=(128, 1023), shutdown=0x34, gains=(1920, 100, 0, 0, 800),
    current=(2047, 2.69),
    extra=tuple((f"External_Port_Mode_{n}", 55 + n, 1, "RW", 3, {"minimum": 0, "maximum": 3})
                for n in (1, 2, 3)),
    indirect=tuple((f"External_Port_Data_{n}", 150 + 2 * n, 2, "RW", 0) for n in (1, 2, 3))
    + _INDIRECT_56,
    memory_size=662, max_speed_rpm=30.0, nominal_voltage=12.0,
    # 10.6 N m at 12.0 V, 4.4 A; backlash 15 arcmin (e-Manual, XM540-W270-T/R, Specifications)
    actuator=Actuator(10.6, 4.4, 12.0, backlash_deg=0.25, friction_nm=0.424,
                      source=_X_SOURCE),
    datasheet="ROBOTIS e-Manual, XM540-W270-T/R, Control Table")

_ACCELERATION_LIMIT = (("Acceleration_Limit", 40, 4, "RW", 32767,
                        {"minimum": 0, "maximum": 32767}),)

# Model number 30 (the same number as MX-28 on Protocol 1.0); firmware byte 45 chosen.
MX_28_P2 = _x_series(
    name="MX-28(2.0)", model_number=30, firmware=45, baud_max=7, drive_max=5,
    modes=(1, 3, 4, 16), protocol_type=(1, 2), temp_limit=80, voltage=(160, 95, 95, 160),
    velocity_limit=(380, 1023), shutdown=0x34, gains=(1920, 100, 0, 0, 850),
    current=None, extra=_ACCELERATION_LIMIT, indirect=_INDIRECT_56,
    memory_size=662, max_speed_rpm=55.0, nominal_voltage=12.0,
    startup_configuration=False, backup_ready=False,
    # 2.5 N m at 12.0 V, 1.4 A; backlash 0.33 degree (e-Manual, MX-28)
    actuator=Actuator(2.5, 1.4, 12.0, backlash_deg=0.33, friction_nm=0.1,
                      source=_X_SOURCE),
    datasheet="ROBOTIS e-Manual, MX-28(2.0), Control Table")

# Model number 311; firmware byte 45 chosen.
MX_64_P2 = _x_series(
    name="MX-64(2.0)", model_number=311, firmware=45, baud_max=7, drive_max=5,
    modes=(0, 1, 3, 4, 5, 16), protocol_type=(1, 2), temp_limit=80, voltage=(160, 95, 95, 160),
    velocity_limit=(435, 1023), shutdown=0x34, gains=(1920, 100, 0, 0, 850),
    current=(1941, 3.36), extra=_ACCELERATION_LIMIT, indirect=_INDIRECT_56,
    memory_size=662, max_speed_rpm=63.0, nominal_voltage=12.0,
    startup_configuration=False, backup_ready=False,
    # 6.0 N m at 12.0 V, 4.1 A
    actuator=Actuator(6.0, 4.1, 12.0, backlash_deg=0.33, friction_nm=0.24,
                      source=_X_SOURCE),
    datasheet="ROBOTIS e-Manual, MX-64(2.0), Control Table")

MODELS = (XL430_W250, XL330_M288, XL330_M077, XM430_W350, XM540_W270, MX_28_P2, MX_64_P2)
