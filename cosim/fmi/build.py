"""Build the C FMUs in ``fmus/<name>/`` (FMI 2.0 and 3.0 co-simulation).

A model directory holds ``fmu.json`` (identifier, description, number of hidden
states, C sources, and either ``python_type`` - a registered native component
whose variable list is the single source of truth - or an explicit
``variables`` list), the physics in C (``model.c``, see
``fmus/common/cosim_model.h``) and two generated files, ``vars.h`` and
``modelDescription.xml``, that :func:`generate` rewrites from the variable list
so C, XML and Python cannot drift. :func:`build_fmu` compiles with gcc against
the FMI headers shipped in fmpy (``fmpy/c-code``) and zips the FMU.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import tempfile
import uuid
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable
from xml.sax.saxutils import quoteattr

from ..component import Boolean, Causality, Integer, Real, String, Variable, VarType
from ..errors import UserError
from ..models.kernels import CFLAGS as KERNEL_CFLAGS
from ..models.kernels import HERE as KERNEL_DIR

REPO = Path(__file__).resolve().parents[2]
FMU_SRC = REPO / "fmus"
COMMON = FMU_SRC / "common"
BUILD_DIR = FMU_SRC / "build"
GENERATOR = "cosim.fmi.build"


def fmi_headers() -> Path:
    """Directory of the FMI 2/3 C headers shipped with fmpy."""
    import fmpy
    return Path(fmpy.__file__).parent / "c-code"


@dataclass
class FmuSpec:
    """What one C FMU is: identifier, variables (vr = list index), C sources."""

    model_identifier: str
    description: str
    variables: list[Variable]
    source_dir: Path
    sources: list[str]
    n_states: int = 0
    default_step: float | None = None
    python_type: str | None = None
    c_constants: dict | None = None   # C name -> "module:attribute" (float or dict of dicts)
    kernels: tuple[str, ...] = ()     # sources in cosim/models/kernels/ (the model's physics)

    @property
    def guid(self) -> str:
        """Deterministic GUID: changes whenever the interface changes."""
        key = self.model_identifier + "|" + "|".join(
            f"{v.name}:{v.type.value}:{v.causality.value}:{v.variability.value}:{v.start}"
            for v in self.variables)
        return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "cosim-fmu:" + key)) + "}"


def _variable_from_json(d: dict) -> Variable:
    kind = d.pop("type", "Real")
    maker = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}[kind]
    return maker(**d)


def load_spec(model_dir: str | os.PathLike) -> FmuSpec:
    """Read ``fmu.json`` of a model directory (variables from the Python twin if named)."""
    model_dir = Path(model_dir)
    cfg_path = model_dir / "fmu.json"
    try:
        cfg = json.loads(cfg_path.read_text())
    except FileNotFoundError:
        raise UserError("no fmu.json in the model directory", str(model_dir)) from None
    except json.JSONDecodeError as e:
        raise UserError(f"invalid JSON: {e}", str(cfg_path)) from None
    if "python_type" in cfg:
        from .. import registry
        md = registry.describe(cfg["python_type"])
        variables = list(md.variables)
        description = cfg.get("description") or md.description
        step = cfg.get("default_step", md.default_step)
    else:
        variables = [Variable(**{**_variable_from_json(dict(v)).__dict__, "vr": i})
                     for i, v in enumerate(cfg["variables"])]
        description = cfg.get("description", "")
        step = cfg.get("default_step")
    for i, v in enumerate(variables):
        if v.vr != i:
            raise UserError(f"variable '{v.name}' has vr {v.vr}, expected {i}", str(cfg_path))
    return FmuSpec(model_identifier=cfg.get("model_identifier", model_dir.name),
                   description=description, variables=variables, source_dir=model_dir,
                   sources=cfg.get("sources", ["model.c"]), n_states=int(cfg.get("n_states", 0)),
                   default_step=step, python_type=cfg.get("python_type"),
                   c_constants=cfg.get("c_constants"), kernels=tuple(cfg.get("kernels", ())))


# generated files -----------------------------------------------------------------
def _c_ident(name: str) -> str:
    return "".join(ch if ch.isalnum() or ch == "_" else "_" for ch in name)


def _c_double(x: float) -> str:
    import math
    if math.isnan(x):
        return "NAN"
    if math.isinf(x):
        return "INFINITY" if x > 0 else "-INFINITY"
    return repr(float(x))


def _c_string(text: str) -> str:
    return json.dumps(text)  # a valid C string literal for printable text


def _resolve(ref: str):
    import importlib
    mod, _, attr = ref.partition(":")
    obj = importlib.import_module(mod)
    for part in attr.split("."):
        obj = getattr(obj, part)
    return obj


def _render_constants(spec: FmuSpec) -> list[str]:
    """C definitions of Python constants named in ``fmu.json`` (one source of truth)."""
    out = []
    for cname, ref in (spec.c_constants or {}).items():
        value = _resolve(ref)
        if isinstance(value, (int, float)):
            out.append(f"#define {cname} {_c_double(value)}  /* {ref} */")
        elif isinstance(value, dict) and all(isinstance(r, dict) for r in value.values()):
            rows = list(value)
            keys = list(value[rows[0]])
            out.append(f"/* {ref}: rows {', '.join(rows)} */")
            out.append(f"#define N_{cname} {len(rows)}")
            out += [f"#define {cname}_{_c_ident(k)} {j}" for j, k in enumerate(keys)]
            out.append(f"static const char *const {cname}_NAMES[{len(rows)}] = "
                       f"{{{', '.join(_c_string(r) for r in rows)}}};")
            body = ",\n    ".join("{" + ", ".join(_c_double(value[r][k]) for k in keys) + "}"
                                  for r in rows)
            out.append(f"static const double {cname}[{len(rows)}][{len(keys)}] = {{\n    {body}}};")
        else:
            raise UserError(f"constant {ref} must be a number or a dict of dicts of numbers",
                            str(spec.source_dir / "fmu.json"))
    return out


def render_vars_h(spec: FmuSpec) -> str:
    """The C header with value references, start values, types and constants."""
    vs = spec.variables
    strings = [v for v in vs if v.type == VarType.STRING]
    lines = [f"/* Generated by {GENERATOR} from the variable list of "
             f"'{spec.python_type or spec.model_identifier}'. Do not edit. */",
             "#ifndef VARS_H", "#define VARS_H", "", "#include <math.h>", "",
             f'#define MODEL_IDENTIFIER "{spec.model_identifier}"',
             f'#define MODEL_GUID "{spec.guid}"',
             f"#define N_VARS {len(vs)}", f"#define N_STATES {spec.n_states}",
             f"#define N_STRINGS {len(strings)}", "#define STRING_SIZE 256", ""]
    if spec.default_step:     # the DefaultExperiment step: a model may precompute for it
        lines[-1:-1] = [f"#define DEFAULT_STEP {_c_double(float(spec.default_step))}"]
    for v in vs:
        unit = f"  /* {v.unit} */" if v.unit else ""
        lines.append(f"#define VR_{_c_ident(v.name)} {v.vr}{unit}")
    for j, v in enumerate(strings):
        lines.append(f"#define SLOT_{_c_ident(v.name)} {j}")
    starts = ", ".join("0.0" if v.type == VarType.STRING else _c_double(float(v.start or 0))
                       for v in vs)
    types = "".join({"Real": "R", "Integer": "I", "Boolean": "B", "String": "S"}[v.type.value]
                    for v in vs)
    settable = ", ".join("0" if v.causality in (Causality.OUTPUT, Causality.CALCULATED_PARAMETER)
                         else "1" for v in vs)
    names = ", ".join(_c_string(v.name) for v in vs)
    slots = {v.name: j for j, v in enumerate(strings)}
    lines += ["", f"static const double START_VALUES[N_VARS] = {{{starts}}};",
              f'static const char VAR_TYPE[N_VARS + 1] = "{types}";',
              f"static const char VAR_SETTABLE[N_VARS] = {{{settable}}};",
              f"static const char *const VAR_NAME[N_VARS] = {{{names}}};",
              "/* string slot of each variable (-1: not a String) */",
              f"static const int STRING_SLOT[N_VARS] = "
              f"{{{', '.join(str(slots.get(v.name, -1)) for v in vs)}}};",
              f"static const char *const STRING_START[N_STRINGS + 1] = "
              f"{{{''.join(_c_string(str(v.start or '')) + ', ' for v in strings)}0}};", ""]
    consts = _render_constants(spec)
    if consts:
        lines += consts + [""]
    lines += ["#endif", ""]
    return "\n".join(lines)


def _units_xml(spec: FmuSpec, indent: str = "    ") -> list[str]:
    from .. import units
    out = []
    for u in sorted({v.unit for v in spec.variables if v.unit}):
        try:
            dims, factor, offset = units.parse(u)
        except Exception:
            out.append(f"{indent}<Unit name={quoteattr(u)}/>")
            continue
        attrs = "".join(f' {n}="{e}"' for n, e in zip(("m", "kg", "s", "A", "K", "rad"), dims) if e)
        if factor != 1.0:
            attrs += f' factor="{factor!r}"'
        if offset != 0.0:
            attrs += f' offset="{offset!r}"'
        out.append(f"{indent}<Unit name={quoteattr(u)}><BaseUnit{attrs}/></Unit>")
    return out


def _fmt(v: Variable, value) -> str:
    import math
    if v.type == VarType.STRING:
        return quoteattr(str(value or ""))[1:-1]
    if v.type == VarType.BOOLEAN:
        return "true" if value else "false"
    if v.type == VarType.INTEGER:
        return str(int(value or 0))
    x = float(value or 0.0)
    if math.isnan(x):
        return "NaN"
    if math.isinf(x):
        return "INF" if x > 0 else "-INF"
    return repr(x)


def _initial(v: Variable) -> str:
    # inputs take no 'initial'; everything else is exact (start value given), so
    # no InitialUnknowns are needed and outputs are valid before initialization
    return "" if v.causality == Causality.INPUT else ' initial="exact"'


def _common_attrs(v: Variable) -> str:
    desc = f" description={quoteattr(v.description)}" if v.description else ""
    return (f'name={quoteattr(v.name)} valueReference="{v.vr}"{desc} '
            f'causality="{v.causality.value}" variability="{v.variability.value}"{_initial(v)}')


def render_model_description(spec: FmuSpec, fmi_version: int = 2) -> str:
    """modelDescription.xml (FMI 2.0 or 3.0 co-simulation) for ``spec``."""
    vs = spec.variables
    index = {v.name: i + 1 for i, v in enumerate(vs)}
    step = f' stepSize="{spec.default_step!r}"' if spec.default_step else ""
    cs = (f'modelIdentifier="{spec.model_identifier}" canHandleVariableCommunicationStepSize="true"'
          f' canGetAndSetFMUstate="true" canSerializeFMUstate="true"')
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             f"<!-- Generated by {GENERATOR}; edit the variable list of "
             f"'{spec.python_type or spec.model_identifier}', not this file. -->"]
    if fmi_version == 2:
        lines += [f'<fmiModelDescription fmiVersion="2.0" modelName="{spec.model_identifier}" '
                  f'guid="{spec.guid}" description={quoteattr(spec.description)} '
                  f'generationTool="cosim" variableNamingConvention="flat" numberOfEventIndicators="0">',
                  f"  <CoSimulation {cs}/>"]
    else:
        cs = cs.replace("FMUstate", "FMUState")
        lines += [f'<fmiModelDescription fmiVersion="3.0" modelName="{spec.model_identifier}" '
                  f'instantiationToken="{spec.guid}" description={quoteattr(spec.description)} '
                  f'generationTool="cosim" variableNamingConvention="flat">',
                  f"  <CoSimulation {cs}/>"]
    units = _units_xml(spec)
    if units:
        lines += ["  <UnitDefinitions>", *units, "  </UnitDefinitions>"]
    lines.append(f'  <DefaultExperiment startTime="0.0"{step}/>')
    lines.append("  <ModelVariables>")
    for v in vs:
        unit = f" unit={quoteattr(v.unit)}" if v.unit and v.type == VarType.REAL else ""
        if fmi_version == 2:
            lines.append(f"    <ScalarVariable {_common_attrs(v)}>")
            lines.append(f'      <{v.type.value} start="{_fmt(v, v.start)}"{unit}/>')
            lines.append("    </ScalarVariable>")
        else:
            tag = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean",
                   "String": "String"}[v.type.value]
            if v.type == VarType.STRING:
                lines.append(f'    <String {_common_attrs(v)}><Start value="{_fmt(v, v.start)}"/></String>')
            else:
                lines.append(f'    <{tag} {_common_attrs(v)} start="{_fmt(v, v.start)}"{unit}/>')
    if fmi_version == 3:   # FMI 3 requires the independent variable; the wrappers serve it
        unit = ' unit="s"' if any(v.unit == "s" for v in vs) else ""   # only a defined unit
        lines.append(f'    <Float64 name="time" valueReference="{len(vs)}" '
                     f'causality="independent" variability="continuous"{unit}/>')
    lines.append("  </ModelVariables>")
    lines.append("  <ModelStructure>")
    outputs = [v for v in vs if v.causality == Causality.OUTPUT]
    if fmi_version == 2 and outputs:
        lines.append("    <Outputs>")
    for v in outputs:
        dep = ""
        if v.depends_on is not None:
            refs = [str(index[d]) if fmi_version == 2 else str(index[d] - 1) for d in v.depends_on]
            dep = f' dependencies="{" ".join(refs)}"'
        if fmi_version == 2:
            lines.append(f'      <Unknown index="{index[v.name]}"{dep}/>')
        else:
            lines.append(f'    <Output valueReference="{v.vr}"{dep}/>')
    if fmi_version == 2 and outputs:
        lines.append("    </Outputs>")
    lines += ["  </ModelStructure>", "</fmiModelDescription>", ""]
    return "\n".join(lines)


def generate(spec: FmuSpec, check: bool = False) -> list[Path]:
    """Write ``vars.h`` and ``modelDescription.xml`` into the model directory.

    With ``check=True`` nothing is written; returns the files that are out of date.
    """
    stale = []
    for name, text in (("vars.h", render_vars_h(spec)),
                       ("modelDescription.xml", render_model_description(spec, 2))):
        path = spec.source_dir / name
        if not path.exists() or path.read_text() != text:
            stale.append(path)
            if not check:
                path.write_text(text)
    return stale


# compile + package -------------------------------------------------------------------
def package_fmu(model_description: str, c_files: Iterable[str | os.PathLike],
                include_dirs: Iterable[str | os.PathLike], target: str | os.PathLike,
                where: str = "") -> Path:
    """Compile ``c_files`` with gcc and zip them with ``model_description`` into ``target``.

    The model identifier and FMI version (2 or 3) are read from the XML; the C
    sources (and headers among ``c_files``) are copied to ``sources/``. ``where`` locates
    compiler errors.
    """
    import re
    import fmpy

    ident = re.search(r'modelIdentifier="([^"]+)"', model_description)
    version = re.search(r'fmiVersion="([23])', model_description)
    if not ident or not version:
        raise UserError("model description has no modelIdentifier or fmiVersion 2/3", where)
    ident, fmi3 = ident.group(1), version.group(1) == "3"
    target = Path(target)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise UserError(f"cannot create the output directory: {e.strerror}",
                        str(target.parent)) from None
    if target.is_dir():
        raise UserError("is a directory, cannot write the FMU there", str(target))
    c_files = [Path(f) for f in c_files]
    with tempfile.TemporaryDirectory(prefix="cosim_fmu_build_") as tmp:
        root = Path(tmp) / "fmu"
        lib_dir = root / "binaries" / (fmpy.platform_tuple if fmi3 else fmpy.platform)
        lib_dir.mkdir(parents=True)
        # the kernels' flags: the FMU and the native component run the same bits
        cmd = ["gcc", "-shared", *KERNEL_CFLAGS, *[f"-I{d}" for d in include_dirs], f"-I{fmi_headers()}",
               *[str(f) for f in c_files if f.suffix == ".c"], "-o", str(lib_dir / (ident + fmpy.sharedLibraryExtension)), "-lm"]
        try:
            res = subprocess.run(cmd, capture_output=True, text=True)
        except FileNotFoundError:
            raise UserError("gcc not found: building the C FMUs needs a C compiler on "
                            "PATH", where) from None
        if res.returncode != 0:
            raise UserError(f"gcc failed (exit {res.returncode}):\n{res.stderr.strip()}\n"
                            f"command: {' '.join(cmd)}", where)
        (root / "modelDescription.xml").write_text(model_description)
        (root / "sources").mkdir()
        for f in c_files:
            shutil.copy(f, root / "sources" / f.name)
        partial = Path(tmp) / "out.fmu"
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as zf:
            for p in sorted(root.rglob("*")):
                if p.is_file():
                    zf.write(p, p.relative_to(root).as_posix())
        shutil.move(str(partial), target)
    return target


def build_fmu(model_dir: str | os.PathLike, out_dir: str | os.PathLike | None = None,
              fmi_version: int = 2) -> Path:
    """Compile one model directory into ``<out_dir>/<identifier>[_fmi3].fmu``; returns the path.

    ``vars.h`` and ``modelDescription.xml`` for the build are rendered from the
    variable list, not taken from the checked-in copies (see :func:`generate`).
    """
    spec = load_spec(model_dir)
    out_dir = Path(out_dir or BUILD_DIR)
    suffix = "" if fmi_version == 2 else "_fmi3"
    with tempfile.TemporaryDirectory(prefix="cosim_fmu_gen_") as gen:
        (Path(gen) / "vars.h").write_text(render_vars_h(spec))
        wrapper = COMMON / ("fmi2_cs.c" if fmi_version == 2 else "fmi3_cs.c")
        kernels = [KERNEL_DIR / k for k in spec.kernels]
        if kernels:   # the headers go into sources/ too, so the FMU's sources are complete
            kernels += sorted(KERNEL_DIR.glob("*.h"))
        return package_fmu(render_model_description(spec, fmi_version),
                           [wrapper, *[spec.source_dir / s for s in spec.sources], *kernels],
                           [gen, spec.source_dir, COMMON, KERNEL_DIR],
                           out_dir / f"{spec.model_identifier}{suffix}.fmu", str(spec.source_dir))


def model_dirs(root: str | os.PathLike = FMU_SRC) -> list[Path]:
    """The model directories (those with an ``fmu.json``) under ``root``."""
    if not (Path(root) / "common" / "cosim_model.h").exists():
        raise UserError("the C FMU sources are not here (cosim fmu build needs a source "
                        "checkout with fmus/)", str(root))
    return sorted(p.parent for p in Path(root).glob("*/fmu.json"))


def unbuilt_hint(path: str | os.PathLike) -> str | None:
    """For a missing ``.../fmus/build/<identifier>[_fmi3].fmu`` of a source checkout:
    the exact command that builds it; otherwise None."""
    path = Path(path)
    src = path.parent.parent
    if path.suffix != ".fmu" or path.parent.name != "build" or \
            not (src / "common" / "cosim_model.h").exists():
        return None
    stem = path.stem[:-len("_fmi3")] if path.stem.endswith("_fmi3") else path.stem
    for d in sorted(p.parent for p in src.glob("*/fmu.json")):
        try:
            ident = load_spec(d).model_identifier
        except UserError:
            continue
        if ident == stem:
            out = "" if path.parent.resolve() == BUILD_DIR.resolve() else f" -o {path.parent}"
            return (f"it is the shipped FMU of {d}, not built yet: build it with "
                    f"`cosim fmu build {d.name}{out}` (all of them: `cosim fmu build{out}`)")
    return None


def build_all(out_dir: str | os.PathLike | None = None, fmi3: bool = True,
              names: Iterable[str] | None = None, regenerate: bool = True) -> list[Path]:
    """Regenerate the checked-in generated files and build every shipped FMU."""
    built = []
    wanted = set(names) if names else None
    dirs = model_dirs()
    unknown = (wanted or set()) - {d.name for d in dirs}
    if unknown:
        raise UserError(f"no model directory {', '.join(sorted(unknown))} "
                        f"(have: {', '.join(d.name for d in dirs)})", str(FMU_SRC))
    for d in dirs:
        if wanted and d.name not in wanted:
            continue
        if regenerate:
            generate(load_spec(d))
        built.append(build_fmu(d, out_dir, 2))
        if fmi3:
            built.append(build_fmu(d, out_dir, 3))
    return built


def main(argv: list[str] | None = None) -> int:
    import argparse
    p = argparse.ArgumentParser(prog="build_fmus", description=__doc__.split("\n")[0])
    add_arguments(p)
    return run(p.parse_args(argv))


def add_arguments(p) -> None:
    p.add_argument("names", nargs="*", help="model directories under fmus/ (default: all)")
    p.add_argument("-o", "--out", default=str(BUILD_DIR), help="output directory (fmus/build)")
    p.add_argument("--no-fmi3", action="store_true", help="build only the FMI 2.0 FMUs")
    p.add_argument("--check", action="store_true",
                   help="only check that the generated vars.h/modelDescription.xml are up to date")


def run(args) -> int:
    if args.check:
        dirs = model_dirs()
        unknown = set(args.names or ()) - {d.name for d in dirs}
        if unknown:
            raise UserError(f"no model directory {', '.join(sorted(unknown))} "
                            f"(have: {', '.join(d.name for d in dirs)})", str(FMU_SRC))
        stale = [p for d in dirs if not args.names or d.name in args.names
                 for p in generate(load_spec(d), check=True)]
        for p in stale:
            print(f"out of date: {p} (run python tools/build_fmus.py)")
        return 1 if stale else 0
    for path in build_all(args.out, fmi3=not args.no_fmi3, names=args.names or None):
        print(path)
    return 0
