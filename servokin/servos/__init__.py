"""Servo models as data, shared by the drivers and the simulator (and nothing else).

One frozen :class:`Register` per control-table item and one :class:`ModelSpec` per servo
model (:mod:`.registers`), the tables in one module per family, each citing its datasheet:

* :mod:`.dynamixel_x`: DYNAMIXEL X series and MX(2.0) (Protocol 2.0)
* :mod:`.dynamixel_xl320`: DYNAMIXEL XL-320 (Protocol 2.0, a table of its own)
* :mod:`.dynamixel_ax`: DYNAMIXEL AX (Protocol 1.0)
* :mod:`.feetech`: Feetech STS/SMS and SCS

Register names are the same for the same thing on every model (``Present_Position``,
``Torque_Enable``, ``Present_Voltage``, ``Min_Position_Limit``...), so code that reads a status
does not care which vendor it talks to; where a datasheet uses another name, the comment beside
the entry gives it. Items that differ in meaning keep their own names (``Profile_Velocity`` on
X series, ``Moving_Speed`` on AX, ``Goal_Speed`` on STS).

Lookups::

    spec = model("XL430-W250")               # by name, case and "-"/"_" insensitive
    spec = model_by_number(777, "feetech")   # by model number (per protocol)
    reg = spec.register("Present_Position")
    raw = reg.encode(-300, spec.byteorder)   # bytes; ValueError when it does not fit
    value = reg.decode(raw, spec.byteorder)

Model numbers and firmware bytes differ between sources for some models; a spec is frozen, so
make a variant with ``variant(spec, model_number=..., firmware=...)``.
"""

from __future__ import annotations

from types import MappingProxyType
from typing import Mapping

from . import dynamixel_ax, dynamixel_x, dynamixel_xl320, feetech
from .dynamixel_ax import AX_12A
from .dynamixel_x import (MX_28_P2, MX_64_P2, XL330_M077, XL330_M288, XL430_W250, XM430_W350,
                          XM540_W270)
from .dynamixel_xl320 import XL_320
from .feetech import (SCS0009, STS3215, STS3215_C001, STS3215_C018, STS3215_C044,
                      STS3215_C046)
from .registers import (ACCESSES, DEFAULT_FAMILIES, ENCODINGS, FAMILIES, FAULT_WORDS,
                        PROTOCOLS, ModelSpec, Register, decode_sign_magnitude,
                        encode_sign_magnitude, variant)

__all__ = [
    "ACCESSES", "AX_12A", "DEFAULT_FAMILIES", "DEFAULT_MODELS", "ENCODINGS", "FAMILIES",
    "FAULT_WORDS", "MODELS", "MX_28_P2", "MX_64_P2", "ModelSpec", "PROTOCOLS", "Register",
    "SCS0009", "STS3215", "STS3215_C001", "STS3215_C018", "STS3215_C044", "STS3215_C046",
    "XL330_M077", "XL330_M288", "XL430_W250", "XL_320", "XM430_W350", "XM540_W270",
    "decode_sign_magnitude", "encode_sign_magnitude", "model", "model_by_number", "models_for", "variant",
]

# Every model, by name; the first of a protocol's models with a given model number is the one
# model_by_number finds (the STS3215 gear variants answer the same number as STS3215).
MODELS: Mapping[str, ModelSpec] = MappingProxyType({
    spec.name: spec
    for family in (dynamixel_x, dynamixel_xl320, dynamixel_ax, feetech)
    for spec in family.MODELS})

# The model a protocol's servos are when nobody says otherwise.
DEFAULT_MODELS: Mapping[str, str] = MappingProxyType(
    {"dxl2": "XL430-W250", "dxl1": "AX-12A", "feetech": "STS3215"})


def _key(name: str) -> str:
    # "MX-28(2.0)", "mx-28-2.0" and "MX_28_2.0" are one name
    key = name.upper().replace("_", "-").replace(" ", "-").replace("(", "-").replace(")", "")
    return key.strip("-")


def model(name: str) -> ModelSpec:
    """The spec of a model by name (``"XL430-W250"``, ``"xl430_w250"``, ``"sts3215"``)."""
    for spec in MODELS.values():
        if _key(spec.name) == _key(name):
            return spec
    raise KeyError(f"unknown servo model {name!r}; known: " + ", ".join(MODELS))


def model_by_number(number: int, protocol: str | None = None) -> ModelSpec:
    """The spec whose model number is ``number`` (within ``protocol`` when given: numbers of
    different vendors are independent)."""
    for spec in MODELS.values():
        if spec.model_number == number and protocol in (None, spec.protocol):
            return spec
    where = f" for {protocol}" if protocol else ""
    raise KeyError(f"unknown model number {number}{where}; known: "
                   + ", ".join(f"{s.name}={s.model_number}" for s in MODELS.values()))


def models_for(protocol: str) -> tuple[ModelSpec, ...]:
    """The models that speak ``protocol``."""
    if protocol not in PROTOCOLS:
        raise ValueError(f"unknown protocol {protocol!r}; known: {', '.join(PROTOCOLS)}")
    return tuple(spec for spec in MODELS.values() if spec.protocol == protocol)
