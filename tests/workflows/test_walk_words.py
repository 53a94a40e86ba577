"""The walk's summary in plain English: "8.500 units along the 6 x 4 rectangle (20 units
around)", not "8.500 unit of the 6 x 4 rectangle (20 round)"; a symbol stays a symbol."""

from __future__ import annotations

from servokin.cli.walk import describe

SUMMARY = {"frames": 1700, "timer": 8500, "speed": 1.0, "distance": 8.5, "path_size": [6, 4],
           "corners": 1, "position": (0.0, 0.0, 0.0), "heading_deg": 90.0,
           "skeleton": {"from": "standing", "to": "stride 1", "fraction": 0.15}, "ball": None}


def test_the_walked_distance_reads_as_english():
    first = describe(SUMMARY, "unit").splitlines()[0]
    assert "8.500 units along the 6 x 4 rectangle (20 units around), 1 corner turned" in first


def test_a_unit_symbol_is_not_pluralised():
    first = describe(SUMMARY, "m").splitlines()[0]
    assert "8.500 m along the 6 x 4 rectangle (20 m around)" in first
