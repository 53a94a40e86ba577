"""One test per defect of dynamixel-sdk 4.1 and feetech-servo-sdk 1.0.0 that the drivers work
around, each against the simulated bus with the fault that provokes it.

Every defect has a scenario (a function of the bus and the simulated bus, returning what was
observed) and two tests: with the workaround the scenario comes out right; with that one
workaround switched off (``workarounds=`` every other one) the defect shows. The second test
is what proves the first can fail: it is the first test's assertion, failing, kept as a test.
"""

from __future__ import annotations

import time

import pytest
import scservo_sdk
from scservo_sdk import scservo_def

from servokin.buses.dynamixel import DynamixelBus
from servokin.buses.feetech import FeetechBus
from servokin.errors import CommunicationError, NoReplyError, PortError, ServokinError
from servokin.sim import FaultConfig, HardwareErrorPlan
from servokin.sim.faults import FaultInjector

from helpers import make_protocol_sim as make_sim
from .conftest import driver


def without(protocol: str, *names: str) -> tuple[str, ...]:
    """All the workarounds of the protocol's driver but ``names``."""
    cls = FeetechBus if protocol == "feetech" else DynamixelBus
    assert set(names) <= set(cls.WORKAROUNDS)
    return tuple(w for w in cls.WORKAROUNDS if w not in names)


def on_or_off(request_param: str, protocol: str, name: str):
    return None if request_param == "on" else without(protocol, name)


SETTINGS = ["on", "off"]


# -- stale (late) replies accepted by the Feetech SDK -------------------------------------------

def late_reply_scenario(workarounds) -> tuple[int, int]:
    """A read whose reply comes late (the `late` fault) times out; the servo then moves; the
    next read must see where it is now, not the stale reply. Returns (read, truth)."""
    sim = make_sim("feetech")
    bus = driver(sim, workarounds=workarounds, retries=0)
    sim.servo(1).set_position(1000)
    # 300 ms: far beyond the driver's ~4 ms timeout, so even a test process that loses the
    # CPU for a while on a busy machine still times out before the reply comes
    late_s = 0.3
    sim.faults = FaultInjector(FaultConfig(late=1.0, late_ms=late_s * 1000))
    with pytest.raises(NoReplyError):
        bus.read(1, "Present_Position")
    assert sim.counts["late"] == 1
    sim.faults = FaultInjector(FaultConfig())
    time.sleep(late_s + 0.05)             # the late reply has arrived and waits in the buffer
    sim.servo(1).set_position(3000)
    return bus.read(1, "Present_Position"), 3000


def test_late_reply_is_not_taken_as_the_next_answer():
    read, truth = late_reply_scenario(None)
    assert read == truth


def test_late_reply_defect_shows_without_the_input_flush():
    read, truth = late_reply_scenario(without("feetech", "flush-input", "quiet-line"))
    assert read == 1000 != truth          # the SDK returned the stale position as success


# -- sticky busy flag after an exception -------------------------------------------------------

def unplug_scenario(protocol: str, workarounds) -> str:
    """The adapter vanishes in the middle of a transaction (the `unplug` fault): the SDK's
    ``is_using`` flag stays set. Plugged back in and reopened, the bus must work again."""
    sim = make_sim(protocol, faults=FaultConfig(unplug_after=3))
    bus = driver(sim, workarounds=workarounds)
    with pytest.raises(PortError):
        for _ in range(10):
            bus.read(1, "Present_Position")
    assert sim.counts["unplug"] == 1
    sim.plug_in()
    bus.reopen()
    try:
        bus.read(1, "Present_Position")
    except CommunicationError as error:
        return str(error)
    return "ok"


@pytest.mark.parametrize("protocol", ["dxl2", "dxl1", "feetech"])
def test_bus_works_again_after_an_exception_inside_a_transaction(protocol):
    assert unplug_scenario(protocol, None) == "ok"


@pytest.mark.parametrize("protocol", ["dxl2", "dxl1", "feetech"])
def test_busy_flag_defect_shows_without_the_reset(protocol):
    # The driver's own look at the port after each reply (quiet-line) and, on Feetech, its
    # input flush are what meet the vanished port first (outside the SDK); without them the
    # SDK's write fails inside the transaction.
    off = ("busy-flag", "quiet-line") + (("flush-input",) if protocol == "feetech" else ())
    assert "port is in use" in unplug_scenario(protocol, without(protocol, *off))


def ctrl_c_scenario(protocol: str, workarounds, monkeypatch) -> str:
    """Ctrl-C while the SDK busy-waits for a reply (KeyboardInterrupt out of the port's
    read): the next transaction must work, not answer "port is in use" for ever."""
    sim = make_sim(protocol)
    bus = driver(sim, workarounds=workarounds)
    port = bus._handler.ser
    real_read = port.read

    def interrupted(n):
        monkeypatch.setattr(port, "read", real_read)
        raise KeyboardInterrupt

    monkeypatch.setattr(port, "read", interrupted)
    with pytest.raises(KeyboardInterrupt):
        bus.read(1, "Present_Position")
    try:
        assert bus.read(1, "Present_Position") == sim.servo(1).position
    except CommunicationError as error:
        return str(error)
    return "ok"


@pytest.mark.parametrize("protocol", ["dxl2", "dxl1", "feetech"])
def test_ctrl_c_inside_the_sdk_busy_wait_leaves_the_bus_usable(protocol, monkeypatch):
    assert ctrl_c_scenario(protocol, None, monkeypatch) == "ok"


@pytest.mark.parametrize("protocol", ["dxl2", "dxl1", "feetech"])
def test_ctrl_c_busy_flag_defect_shows_without_the_reset(protocol, monkeypatch):
    assert "port is in use" in ctrl_c_scenario(protocol, without(protocol, "busy-flag"),
                                               monkeypatch)


# -- GroupSyncRead returning 0 for a servo that did not answer ---------------------------------

def dropped_sync_read_scenario(protocol: str, workarounds) -> tuple[int, int]:
    """Sync reads with dropped replies (the `drop` fault) and no retries. Returns (wrong
    values returned as if they were good, errors raised)."""
    sim = make_sim(protocol, faults=FaultConfig(drop=0.2, seed=5))
    bus = driver(sim, workarounds=workarounds, retries=0)
    truth = {1: 1111, 2: 2222, 3: 3033}
    for servo_id, ticks in truth.items():
        sim.servo(servo_id).set_position(ticks)
    wrong = raised = 0
    for _ in range(40):
        try:
            got = bus.read_positions([1, 2, 3])
        except CommunicationError:
            raised += 1
            continue
        wrong += got != truth
    assert sim.counts["drop"] > 0
    return wrong, raised


@pytest.mark.parametrize("protocol", ["dxl2", "feetech"])
def test_sync_read_never_returns_a_value_it_did_not_receive(protocol):
    wrong, raised = dropped_sync_read_scenario(protocol, None)
    assert wrong == 0 and raised > 0


@pytest.mark.parametrize("protocol", ["dxl2", "feetech"])
def test_sync_read_defect_shows_without_the_check(protocol):
    wrong, raised = dropped_sync_read_scenario(protocol, without(protocol, "sync-read-check"))
    assert wrong > 0 and raised == 0      # zeros taken as positions, silently


# -- the process-wide Feetech byte order -------------------------------------------------------

@pytest.fixture
def restore_scs_end():
    yield
    scservo_def.SCS_SETEND(0)


def byte_order_scenario(workarounds):
    """Another part of the process creates an SCS (big-endian) packet handler, which flips
    the SDK's module-global byte order; the STS bus must still read its servos right."""
    sim = make_sim("feetech")
    bus = driver(sim, workarounds=workarounds)
    scservo_sdk.PacketHandler(1)          # e.g. a second bus of SCS servos
    return bus.ping(1)


def test_feetech_byte_order_is_owned_by_the_driver(restore_scs_end):
    info = byte_order_scenario(None)
    assert info.model == "STS3215" and info.model_number == 777


def test_feetech_byte_order_defect_shows_without_owning_it(restore_scs_end):
    info = byte_order_scenario(without("feetech", "byte-order"))
    assert info.model is None and info.model_number == 0x0903   # 777 = 09 03, read big-endian


# -- partial error decoding --------------------------------------------------------------------

@pytest.mark.parametrize("protocol", ["dxl1", "feetech"])
@pytest.mark.parametrize("setting", SETTINGS)
def test_every_fault_bit_of_a_status_packet_is_decoded(protocol, setting):
    # Two faults latched at once (the `hw-error` fault): the SDK names only the first.
    plans = (HardwareErrorPlan(1, "overheating"), HardwareErrorPlan(1, "overload"))
    sim = make_sim(protocol, faults=FaultConfig(hw_errors=plans))
    bus = driver(sim, workarounds=on_or_off(setting, protocol, "error-decoding"))
    assert sim.counts["hw-error"] == 2
    bus.read(1, "Present_Position")
    words = " ".join(bus.reported_faults(1)).lower()
    both = "overheat" in words and "overload" in words
    assert both == (setting == "on")


@pytest.mark.parametrize("setting", SETTINGS)
def test_protocol_2_error_number_is_decoded_behind_the_alert_bit(setting):
    # A servo in alert (voltage: not a shutdown fault, torque stays on) refuses an EEPROM
    # write with torque on: error byte 0x87. The SDK says only "hardware error".
    sim = make_sim("dxl2", faults=FaultConfig(hw_errors=(HardwareErrorPlan(1, "voltage"),)))
    bus = driver(sim, workarounds=on_or_off(setting, "dxl2", "error-decoding"))
    bus.set_torque([1], True)
    with pytest.raises(CommunicationError) as caught:
        bus.write(1, "Return_Delay_Time", 0)
    assert ("access error" in str(caught.value)) == (setting == "on")
    assert bus.alerted_ids == (1,)


# -- the unread status of a unicast Protocol 2.0 Action ------------------------------------------

@pytest.mark.parametrize("setting", SETTINGS)
def test_action_status_is_not_taken_as_the_next_answer(setting):
    # The adapter's latency keeps the Action's status in flight past the next flush. 100 ms,
    # not 5: a test process that lost the CPU for 5 ms between the Action and the next read
    # (a busy machine) found the status arrived, flushed it, and the defect did not show.
    # The SDK's timeout (2 x 64 + 2 ms) stays above the latency, so every reply is awaited.
    sim = make_sim("dxl2", faults=FaultConfig(latency_ms=100))
    # (the reply checks skip a status packet of the wrong shape too, so they go off with it)
    bus = driver(sim, latency_ms=64, retries=0,
                 workarounds=None if setting == "on" else without("dxl2", "action-status",
                                                                  "reply-check"))
    bus.set_torque([1], True)
    bus.reg_write(1, "Goal_Position", 1000)
    bus.action(1)
    assert sim.servo(1).goal == 1000
    # Without the workaround the next read takes the Action's empty status as its answer:
    # its CRC byte comes back as the temperature, as a success.
    try:
        right = bus.read(1, "Present_Temperature") == round(sim.servo(1).temperature)
    except ServokinError:
        right = False
    assert right == (setting == "on")
