"""Three new servos sharing id 1 (how they ship): scan and doctor say that several servos
answer at one id, instead of listing one servo (scan) or blaming power for the others
(doctor)."""

from __future__ import annotations

import json

from helpers import run_cli
from servokin.sim.options import build_bus, from_pairs

PORT = "sim://?ids=1,1,1"


def test_the_simulated_servos_sharing_an_id_do_not_sit_on_one_tick():
    bus = build_bus(from_pairs({"ids": "1,1,1"}))
    assert len({s.position for s in bus.servos}) == 3
    assert len({s.position for s in build_bus(from_pairs({"ids": "1,2,3"})).servos}) == 1


def test_scan_says_several_servos_answer_at_one_id(capsys):
    code, out, _ = run_cli(capsys, ["--port", PORT, "scan"])
    assert code == 3
    assert "several servos answer at id 1" in out and "one at a time" in out
    code, out, _ = run_cli(capsys, ["--port", PORT, "scan", "--json"])
    assert code == 3 and json.loads(out)["servos"][0]["shared_id"] is True


def test_scan_of_servos_at_their_own_ids_is_clean(capsys):
    code, out, _ = run_cli(capsys, ["--port", "sim://?ids=1,2,3", "scan", "--json"])
    assert code == 0
    assert [s["shared_id"] for s in json.loads(out)["servos"]] == [False, False, False]


def test_doctor_says_several_servos_answer_and_not_check_the_power(capsys):
    code, out, _ = run_cli(capsys, ["--port", PORT, "doctor", "--json"])
    assert code == 3
    checks = [c for c in json.loads(out)["checks"] if c["name"] == "answers"]
    assert "more than one servo answers at id 1" in checks[0]["message"]
    for missing in checks[1:]:
        assert "several servos answer together at id 1" in missing["hint"]
        assert "power" not in missing["hint"]
