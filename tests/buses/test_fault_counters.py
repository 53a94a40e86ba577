"""The drivers' fault counters count every recovery: a lost Fast Sync Read reply that the
plain Sync Read makes good, and a stray reply skipped, are transient faults recovered, as a
failed attempt retried is."""

from __future__ import annotations

from helpers import make_protocol_sim as make_sim
from .conftest import driver


def _drop_replies(monkeypatch, sim, which: set[int]) -> None:
    """Drop the replies numbered ``which`` (0 the first one from now on)."""
    count = iter(range(10_000))
    monkeypatch.setattr(sim.faults, "shape",
                        lambda reply: None if next(count) in which else (0.0, reply))
    monkeypatch.setattr(sim.faults, "_per_reply", True)


def test_a_lost_fast_sync_read_reply_made_good_by_a_sync_read_is_counted(monkeypatch):
    sim = make_sim("dxl2")                      # XL430s, firmware 46: Fast Sync Read
    bus = driver(sim)
    try:
        assert bus._has_fast_sync_read([1, 2, 3])
        before = dict(bus.stats)
        _drop_replies(monkeypatch, sim, {0})    # the combined reply of the Fast Sync Read
        assert bus.sync_read("Present_Position", [1, 2, 3]) == {1: 2048, 2: 2048, 3: 2048}
        assert sim.counts["transactions"] >= 2
        assert bus.stats["transient"] - before["transient"] == 1
        assert bus.stats["recovered"] - before["recovered"] == 1
        assert bus.stats["failed"] == before["failed"]
    finally:
        bus.close()


def test_a_failed_attempt_retried_is_counted_once(monkeypatch):
    sim = make_sim("feetech", ids=(1,))
    bus = driver(sim)
    try:
        _drop_replies(monkeypatch, sim, {0})
        assert bus.read(1, "Present_Position") == 2048
        assert (bus.stats["transient"], bus.stats["recovered"], bus.stats["failed"]) == (1, 1, 0)
    finally:
        bus.close()
