"""Reading XML model and trajectory files (CASPR's) safely.

An XML file is read only if it is at most :data:`MAX_XML_BYTES` long, declares no entity (no
"billion laughs" expansion, no external entity: the document type's SYSTEM identifier is never
fetched), has no internal DTD subset, and nests at most :data:`MAX_XML_DEPTH` deep.  Anything else
is refused with one line naming the file and, where known, the line.
"""

from __future__ import annotations

import os
import pathlib
import xml.etree.ElementTree as ET
from xml.parsers import expat

__all__ = ["MAX_XML_BYTES", "MAX_XML_DEPTH", "XmlFileError", "read_xml"]

MAX_XML_BYTES = 1 << 20
"""Largest XML file read, bytes (CASPR's model files are under 8 kB)."""
MAX_XML_DEPTH = 32
"""Deepest element nesting accepted (CASPR's files nest 6 deep)."""


class XmlFileError(ValueError):
    """An XML file that is not read (the message names the file and why)."""


def read_xml(path: str | os.PathLike[str]) -> ET.Element:
    """The root element of the XML file at ``path``; :class:`XmlFileError` if it is missing,
    too large, not well-formed, declares entities or has an internal DTD subset."""
    p = pathlib.Path(path)
    try:
        with p.open("rb") as f:
            data = f.read(MAX_XML_BYTES + 1)
    except OSError as e:
        raise XmlFileError(f"{p}: cannot read ({e.strerror or e})") from None
    if len(data) > MAX_XML_BYTES:
        raise XmlFileError(f"{p}: larger than {MAX_XML_BYTES} bytes: not read") from None
    _screen(p, data)
    try:
        return ET.fromstring(data)
    except ET.ParseError as e:
        raise XmlFileError(f"{p}: not well-formed XML ({e})") from None


def _screen(path: pathlib.Path, data: bytes) -> None:
    """Refuse entity declarations, internal DTD subsets and deep nesting before any tree is built."""
    parser = expat.ParserCreate()
    parser.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    depth = 0

    def refuse(why: str) -> None:
        raise XmlFileError(f"{path}:{parser.CurrentLineNumber}: {why}: not read")

    def doctype(_name: str, _system: str | None, _public: str | None, internal: int) -> None:
        if internal:
            refuse("internal DTD subset (entity declarations are not accepted)")

    def entity(name: str, *_args: object) -> None:
        refuse(f"entity declaration {name!r}")

    def start(_name: str, _attrs: dict[str, str]) -> None:
        nonlocal depth
        depth += 1
        if depth > MAX_XML_DEPTH:
            refuse(f"nested more than {MAX_XML_DEPTH} elements deep")

    def end(_name: str) -> None:
        nonlocal depth
        depth -= 1

    def external(*_args: object) -> int:
        refuse("external entity reference")
        return 0

    parser.StartDoctypeDeclHandler = doctype
    parser.EntityDeclHandler = entity
    parser.UnparsedEntityDeclHandler = entity
    parser.ExternalEntityRefHandler = external
    parser.StartElementHandler = start
    parser.EndElementHandler = end
    try:
        parser.Parse(data, True)
    except expat.ExpatError as e:
        raise XmlFileError(f"{path}:{e.lineno}: not well-formed XML ({expat.ErrorString(e.code)})") from None
