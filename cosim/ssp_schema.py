"""SSP files checked against the standard's own XML schemas (``cosim check``).

The Modelica Association's normative XML Schema 1.0 files of SSP 1.0, as FMPy ships
them (``fmpy/ssp/schema/*.xsd``), validated with lxml: ``.ssd`` (System Structure
Description), ``.ssv`` (Parameter Values), ``.ssm`` (Parameter Mapping) and
``.ssb`` (Signal Dictionary) files, alone or inside an ``.ssp`` archive (every
member of those kinds). A file's schema is chosen by its root element's namespace;
parameter sets, mappings and signal dictionaries inline in an ``.ssd`` (which the
SSD schema admits unchecked, as ``xs:any``) are checked against their own schemas.
Each violation is ``(where, message)`` with ``where`` = ``file:line`` (in an
archive ``archive.ssp!member:line``).
"""

from __future__ import annotations

import zipfile
from functools import lru_cache
from pathlib import Path

from .errors import UserError

_SCHEMAS = {
    "http://ssp-standard.org/SSP1/SystemStructureDescription": "SystemStructureDescription.xsd",
    "http://ssp-standard.org/SSP1/SystemStructureParameterValues":
        "SystemStructureParameterValues.xsd",
    "http://ssp-standard.org/SSP1/SystemStructureParameterMapping":
        "SystemStructureParameterMapping.xsd",
    "http://ssp-standard.org/SSP1/SystemStructureSignalDictionary":
        "SystemStructureSignalDictionary.xsd",
}
SUFFIXES = (".ssd", ".ssv", ".ssm", ".ssb")


@lru_cache(maxsize=None)
def _schema(name: str):
    import fmpy
    from lxml import etree
    path = Path(fmpy.__file__).parent / "ssp" / "schema" / name
    if not path.is_file():
        raise UserError(f"the SSP schema {name} is not installed (it comes with fmpy)",
                        str(path))
    return etree.XMLSchema(etree.parse(str(path)))


def check_bytes(data: bytes, where: str) -> list[tuple[str, str]]:
    """The schema violations of the SSP XML file ``data`` (named ``where``)."""
    from lxml import etree
    try:
        root = etree.fromstring(data, etree.XMLParser(resolve_entities=False, no_network=True))
    except etree.XMLSyntaxError as e:
        return [(f"{where}:{e.lineno}", f"not well-formed XML: {e.msg}")]
    ns = etree.QName(root).namespace
    if ns not in _SCHEMAS:
        return [(f"{where}:{root.sourceline}", f"root element <{etree.QName(root).localname}> "
                 f"in namespace '{ns}' is not an SSP 1.0 file (.ssd, .ssv, .ssm, .ssb)")]
    problems = _violations(_schema(_SCHEMAS[ns]), root, where)
    # the SSD schema takes inline parameter sets, mappings and dictionaries as lax
    # xs:any (unchecked): check each embedded one against its own schema
    for el in root.iter(etree.Element):
        inner = etree.QName(el).namespace
        if inner != ns and inner in _SCHEMAS and etree.QName(el.getparent()).namespace == ns:
            problems += _violations(_schema(_SCHEMAS[inner]), el, where)
    return sorted(problems, key=lambda p: int(p[0].rpartition(":")[2]))


def _violations(schema, element, where: str) -> list[tuple[str, str]]:
    if schema.validate(element):
        return []
    return [(f"{where}:{e.line}", _prefixed(e.message)) for e in schema.error_log]


def _prefixed(message: str) -> str:
    """``message`` with ``{namespace}name`` written ``prefix:name`` (ssd:, ssc:, ...)."""
    from .ssp import NS
    for uri, prefix in NS.items():
        message = message.replace("{" + uri + "}", prefix + ":")
    return message


def check_file(path: str | Path) -> list[tuple[str, str]]:
    """The schema violations of an ``.ssp`` archive (each SSP member) or of one
    ``.ssd``/``.ssv``/``.ssm``/``.ssb`` file."""
    path = Path(path)
    if not path.is_file():
        raise UserError(f"{path} does not exist")
    if path.suffix.lower() == ".ssp":
        try:
            with zipfile.ZipFile(path) as z:
                names = [n for n in z.namelist() if n.lower().endswith(SUFFIXES)]
                if "SystemStructure.ssd" not in names:
                    return [(str(path), "the archive has no SystemStructure.ssd at its top level")]
                return [p for n in names for p in check_bytes(z.read(n), f"{path}!{n}")]
        except zipfile.BadZipFile as e:
            raise UserError(f"not a readable .ssp (zip) archive: {e}", str(path)) from None
    if path.suffix.lower() not in SUFFIXES:
        raise UserError("give an .ssp, .ssd, .ssv, .ssm or .ssb file", str(path))
    return check_bytes(path.read_bytes(), str(path))
