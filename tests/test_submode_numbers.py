"""The submode numbers of links/submodes.py are the dialect's PARAFOIL_SUBMODE enum: in the XML
and in the generated module, name for name and number for number (so the two cannot drift)."""

import xml.etree.ElementTree as ET
from pathlib import Path

import flightsw.modes.submode
from links.mavlink.connection import dialect
from links.submodes import DIALECT_ENUM, Submode

XML = Path(__file__).resolve().parents[1] / "links" / "mavlink" / "parafoil.xml"
DECLARED = {f"{DIALECT_ENUM}_{m.name}": m.value for m in Submode}


def test_the_numbers_are_the_dialect_xml_entries():
    enums = ET.parse(XML).getroot().findall(f"./enums/enum[@name='{DIALECT_ENUM}']")
    assert len(enums) == 1
    entries = {e.get("name"): int(e.get("value")) for e in enums[0].findall("entry")}
    assert entries == DECLARED


def test_the_numbers_are_the_generated_dialect_entries():
    generated = {e.name: value for value, e in dialect.enums[DIALECT_ENUM].items()
                 if e.name != f"{DIALECT_ENUM}_ENUM_END"}
    assert generated == DECLARED
    assert all(getattr(dialect, name) == value for name, value in DECLARED.items())


def test_the_flight_software_uses_the_one_declaration():
    assert flightsw.modes.submode.Submode is Submode
