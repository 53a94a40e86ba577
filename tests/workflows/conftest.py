"""Fixtures for the hardware set-up tests (ports, setup, doctor): a fake computer for
``servokin ports`` and a clean simulated-bus registry for ``setup`` and ``doctor``."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import pytest

from servokin.workflows import adapters
from servokin.sim import BUSES


HERE = Path(__file__).parent


@pytest.fixture(autouse=True)
def _fresh_registry():
    BUSES.reset()
    yield
    BUSES.reset()


@dataclass
class FakePortInfo:
    """What pyserial's ``ListPortInfo`` carries (the attributes servokin reads), no more."""

    device: str
    description: str = "n/a"
    vid: int | None = None
    pid: int | None = None
    serial_number: str | None = None
    manufacturer: str | None = None
    product: str | None = None
    hwid: str = "n/a"


def u2d2(device="/dev/ttyUSB0"):
    return FakePortInfo(device, "USB <-> Serial Converter", 0x0403, 0x6014, "FT4NQ6VB",
                        "FTDI", "USB <-> Serial Converter")


def ftdi(device="/dev/ttyUSB1"):
    return FakePortInfo(device, "FT232R USB UART", 0x0403, 0x6001, "A50285BI", "FTDI",
                        "FT232R USB UART")


def ch340(device="/dev/ttyUSB2"):
    return FakePortInfo(device, "USB Serial", 0x1a86, 0x7523, None, None, "USB Serial")


def cp210x(device="/dev/ttyUSB3"):
    return FakePortInfo(device, "CP2102 USB to UART Bridge Controller", 0x10c4, 0xea60,
                        "0001", "Silicon Labs", "CP2102 USB to UART Bridge Controller")


def arduino(device="/dev/ttyACM0"):
    return FakePortInfo(device, "Arduino Uno", 0x2341, 0x0043, "85736323838351F0A1C1",
                        "Arduino (www.arduino.cc)", None)


class FakeComputer:
    """A Linux computer in a temporary folder: a fake ``/sys`` and ``/proc``, a port list that
    can change between calls, device files with owners and permissions."""

    def __init__(self, root: Path) -> None:
        self.root = root
        (root / "sys").mkdir()
        (root / "proc").mkdir()
        self.listings: list[list[FakePortInfo]] = [[]]
        self.calls = 0
        self.denied: dict[str, str] = {}     # device -> owning group, for ports we may not open
        self.groups_in_db: set[str] = set()  # what the group database says (after next login)

    # what adapters.Host asks
    def comports(self):
        listing = self.listings[min(self.calls, len(self.listings) - 1)]
        self.calls += 1
        return list(listing)

    def exists(self, device: str) -> bool:
        return any(p.device == device for listing in self.listings for p in listing)

    def access(self, device: str, mode: int) -> bool:
        return device not in self.denied

    def stat(self, device: str):
        gid = 20 if self.denied.get(device) == "dialout" else 0
        return os.stat_result((0o20660, 0, 0, 1, 0, gid, 0, 0, 0, 0))

    def group_name(self, gid: int):
        return {20: "dialout", 0: "root"}.get(gid)

    # fixtures in the fake file system
    def ports(self, *infos: FakePortInfo) -> "FakeComputer":
        self.listings = [list(infos)]
        return self

    def latency_timer(self, tty: str, ms: int) -> None:
        d = self.root / "sys/bus/usb-serial/devices" / tty
        d.mkdir(parents=True)
        (d / "latency_timer").write_text(f"{ms}\n")

    def install_brltty(self, running: bool = False) -> None:
        (self.root / "usr/bin").mkdir(parents=True, exist_ok=True)
        (self.root / "usr/bin/brltty").write_text("")
        if running:
            (self.root / "proc/812").mkdir()
            (self.root / "proc/812/comm").write_text("brltty\n")

    def usb_device(self, name: str, vid: str, pid: str, tty: str | None) -> None:
        d = self.root / "sys/bus/usb/devices" / name
        d.mkdir(parents=True)
        (d / "idVendor").write_text(vid + "\n")
        (d / "idProduct").write_text(pid + "\n")
        if tty:
            (self.root / "sys/bus/usb/devices" / f"{name}:1.0" / tty).mkdir(parents=True)

    def host(self) -> adapters.Host:
        return adapters.Host(comports=self.comports, root=self.root, access=self.access,
                             stat=self.stat, exists=self.exists, group_name=self.group_name,
                             session_groups=lambda: set(),
                             member_groups=lambda: set(self.groups_in_db),
                             is_root=lambda: False, platform="linux")


@pytest.fixture
def computer(tmp_path) -> FakeComputer:
    return FakeComputer(tmp_path)
