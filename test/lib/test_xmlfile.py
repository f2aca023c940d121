"""Safe XML reading (cdpr_monitor.xmlfile): CASPR's files are read, hostile ones refused in one line."""

from __future__ import annotations

from pathlib import Path

import pytest

from cdpr_monitor.xmlfile import MAX_XML_BYTES, XmlFileError, read_xml

CASPR = Path(__file__).resolve().parents[2] / "params" / "caspr" / "models"  # unchanged copies (params/caspr/README.md)


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "x.xml"
    p.write_text(text)
    return p


def test_every_caspr_file_is_read() -> None:
    files = sorted(CASPR.glob("*/*.xml"))
    assert len(files) == 15
    for f in files:
        assert read_xml(f).tag in ("bodies_system", "cables", "trajectories")


def test_a_doctype_with_a_system_id_is_read_without_fetching_it(tmp_path: Path) -> None:
    p = _write(tmp_path, '<?xml version="1.0"?>\n<!DOCTYPE cables SYSTEM "/nonexistent/cables.dtd">\n<cables/>')
    assert read_xml(p).tag == "cables"


@pytest.mark.parametrize(("text", "why"), [
    ('<?xml version="1.0"?>\n<!DOCTYPE l [<!ENTITY a "aaaa"><!ENTITY b "&a;&a;&a;">]>\n<l>&b;</l>',
     "internal DTD subset"),
    ('<?xml version="1.0"?>\n<!DOCTYPE l [<!ENTITY x SYSTEM "file:///etc/passwd">]>\n<l>&x;</l>',
     "internal DTD subset"),
    ("<a>" * 40 + "</a>" * 40, "nested more than"),
    ("<a><b></a>", "not well-formed"),
])
def test_hostile_xml_is_refused_in_one_line(tmp_path: Path, text: str, why: str) -> None:
    with pytest.raises(XmlFileError, match=why) as e:
        read_xml(_write(tmp_path, text))
    assert "\n" not in str(e.value) and "x.xml" in str(e.value)


def test_a_large_or_missing_file_is_refused(tmp_path: Path) -> None:
    p = tmp_path / "big.xml"
    p.write_bytes(b"<a>" + b" " * MAX_XML_BYTES + b"</a>")
    with pytest.raises(XmlFileError, match="larger than"):
        read_xml(p)
    with pytest.raises(XmlFileError, match="cannot read"):
        read_xml(tmp_path / "none.xml")
