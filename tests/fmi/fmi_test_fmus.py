"""Building the hand-written test FMUs of tests/fmi/fmus_src (a uniquely named module:
every test folder has a conftest)."""
from pathlib import Path

HERE = Path(__file__).parent


def build_test_fmu(name, version, out, edit=None):
    """Hand-written test FMU ``name`` (tests/fmi/fmus_src/<name>) for FMI ``version``;
    ``edit(xml) -> xml`` changes its model description first."""
    from cosim.fmi.build import COMMON, package_fmu
    src = HERE / "fmus_src" / name
    xml = (src / f"modelDescription{version}.xml").read_text()
    return package_fmu(edit(xml) if edit else xml, [src / f"fmi{version}.c"],
                       [src, HERE / "fmus_src" / "common", COMMON],
                       Path(out) / f"{name}{version}.fmu")

