"""FMPy's SSP tooling (``fmpy.ssp.ssd.read_ssd``, which validates against the SSP 1.0
schema, and the runner ``fmpy.ssp.simulation.simulate_ssp``) as a second peer tool on
cosim's exported archives and the hand-written test system.

What FMPy 0.3 does not support, so it is not compared: its runner ignores the SSD's
parameter bindings (it takes one ``parameter_set`` argument: here built from FMPy's
own reading of the bindings) and String parameters, never applies linear
transformations (its reader looks for them in the ``ssd:`` namespace, where SSP 1.0
has none, so it reads none), starts every connector at 0 instead of the initial
outputs, steps Jacobi-style with its time summed in floating point, and reads only
``.ssp`` archives."""

import zipfile
from pathlib import Path

import numpy as np
import pytest
import yaml

from cosim.observers import read_recording
from cosim.scenario import run_scenario
from cosim.ssp import scenario_data
from cosim.ssp_export import export_ssp

fmpy_ssd = pytest.importorskip("fmpy.ssp.ssd")
from fmpy.ssp.simulation import simulate_ssp  # noqa: E402

from ssp_testdata import DATA, LAG, NESTED, edit, with_lag  # noqa: E402
_TYPES = {"Real": float, "Integer": int, "String": str,
          "Boolean": lambda s: {"true": True, "false": False}[s]}


def _fmpy_reading(archive: Path) -> tuple[dict, list]:
    """FMPy's reading: {component: (source, {parameter: value})}, [(from, to)]."""
    ssd = fmpy_ssd.read_ssd(str(archive))          # validates against the SSD schema
    comps = {}
    for c in ssd.system.elements:
        params = {p.name: _TYPES[p.type](p.value) for b in c.parameterBindings
                  for s in b.parameterValues for p in s.parameters}
        comps[c.name] = (c.source, params)
    cons = [(f"{c.startElement}.{c.startConnector}", f"{c.endElement}.{c.endConnector}")
            for c in ssd.system.connections]
    return comps, cons


def _cosim_reading(archive: Path) -> tuple[dict, list]:
    data = scenario_data(archive)
    root = Path(next(iter(data["components"].values()))["fmu"]).parent
    while not (root / "SystemStructure.ssd").is_file():
        root = root.parent
    comps = {n: (Path(c["fmu"]).relative_to(root).as_posix(), c["parameters"])
             for n, c in data["components"].items()}
    return comps, [(c["from"], c["to"]) for c in data["connections"]]


def _zip(folder: Path, archive: Path) -> Path:
    with zipfile.ZipFile(archive, "w") as z:
        for f in sorted(folder.iterdir()):
            z.write(f, f.name)
    return archive


def _parameter_set(archive: Path):
    """FMPy's reading of the archive's bindings as the one parameter set its runner
    takes (names ``component.variable``; String values left out: unsupported)."""
    ps = fmpy_ssd.ParameterSet(name="bindings")

    def add(system, prefix):
        for b in system.parameterBindings:              # hierarchical names already
            for s in b.parameterValues:
                ps.parameters += [fmpy_ssd.Parameter(name=prefix + p.name, type=p.type,
                                                     value=p.value)
                                  for p in s.parameters if p.type != "String"]
        for c in system.elements:
            if isinstance(c, fmpy_ssd.System):          # nested: names are paths
                add(c, f"{prefix}{c.name}.")
                continue
            for b in c.parameterBindings:
                for s in b.parameterValues:
                    ps.parameters += [fmpy_ssd.Parameter(name=f"{prefix}{c.name}.{p.name}",
                                                         type=p.type, value=p.value)
                                      for p in s.parameters if p.type != "String"]
    add(fmpy_ssd.read_ssd(str(archive)).system, "")
    return ps


def test_fmpy_reads_the_exported_main_job_as_cosim_does(case1_export):
    archive, _, _ = case1_export
    fmpy_comps, fmpy_cons = _fmpy_reading(archive)
    comps, cons = _cosim_reading(archive)
    assert fmpy_comps == comps and len(comps) == 7
    assert fmpy_cons == cons and len(cons) == 13
    assert comps["winch"] == ("resources/motor_winch.fmu",
                              {"parameter_set": "datasheet", "l_start": 0.0815})


@pytest.mark.skipif(not LAG.exists(), reason="run tools/build_fmus.py first")
def test_fmpy_reads_the_hand_written_system_as_cosim_does(tmp_path):
    d = with_lag(DATA, tmp_path)
    archive = _zip(d, tmp_path / "two_lags.ssp")
    fmpy_comps, fmpy_cons = _fmpy_reading(archive)
    comps, cons = _cosim_reading(archive)
    assert fmpy_comps == comps
    assert comps["second"] == ("lag.fmu", {"k": 3.0, "T": 0.2})       # from second.ssv
    assert fmpy_cons == cons == [("first.y", "second.u")]


def _compare_runs(archive: Path, scenario, stop: float, step: float, outputs: list[str],
                  out: Path, fmpy_names: dict | None = None) -> np.ndarray:
    s = run_scenario(scenario, out, plot=False)
    assert s["status"] == "completed", s["error"]
    rec = read_recording(out)
    n = round(stop / step)
    ref = simulate_ssp(str(archive), stop_time=stop, step_size=step,
                       parameter_set=_parameter_set(archive))
    # FMPy's row i holds the values after the step from t_i; cosim's row i + 1
    got = rec[outputs].to_numpy()[1:n + 1]
    want = np.column_stack([ref[(fmpy_names or {}).get(o, o)][:n] for o in outputs])
    assert got.shape == want.shape == (n, len(outputs))
    return got, want


def test_fmpy_runs_an_exported_archive_of_native_components_as_cosim_does(tmp_path):
    """step -> first-order lag -> gain -> gain (native types as pythonfmu FMUs, Jacobi,
    every initial output 0, so FMPy's zero start is no difference): the same bits."""
    sc = {"name": "chain", "stop": 0.5, "base_step": 0.01, "algorithm": "jacobi",
          "components": {"s": {"type": "step", "parameters": {
                             "initial": 0.0, "final": 2.0, "step_time": 0.0505}},
                         "lag": {"type": "first_order_lag", "parameters": {"K": 1.5, "T": 0.1}},
                         "g": {"type": "gain", "parameters": {"k": -3.0}},
                         "sink": {"type": "gain"}},    # FMPy records connectors only
          "connections": ["s.y -> lag.u", "lag.y -> g.u", "g.y -> sink.u"],
          "record": {"format": "csv"}}
    f = tmp_path / "chain.yaml"
    f.write_text(yaml.safe_dump(sc, sort_keys=False))
    export_ssp(f, tmp_path / "chain.ssp")
    got, want = _compare_runs(tmp_path / "chain.ssp", f, 0.5, 0.01, ["lag.y", "g.y"],
                              tmp_path / "cosim")
    assert want[-1, 0] == pytest.approx(3.0, abs=0.1)              # K * final, settling
    assert want[-1, 1] == pytest.approx(-9.0, abs=0.3)
    np.testing.assert_array_equal(got, want)


def _plain_lags(tmp_path) -> Path:
    """The two C lags without what FMPy's runner does not do: the transformation, and
    the unconnected input connector of ``first`` (FMPy drives every input connector,
    from a connection or 0)."""
    ssd = with_lag(DATA, tmp_path) / "SystemStructure.ssd"
    return edit(ssd, ('<ssc:LinearTransformation factor="2.0" offset="0.5"/>', ""),
                ('<ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector>', ""))


@pytest.mark.skipif(not LAG.exists(), reason="run tools/build_fmus.py first")
def test_fmpy_runs_the_hand_written_system_as_cosim_does(tmp_path):
    d = _plain_lags(tmp_path).parent
    archive = _zip(d, tmp_path / "plain_lags.ssp")
    got, want = _compare_runs(archive, archive, 1.0, 0.001, ["first.y", "second.y"],
                              tmp_path / "cosim")
    assert want[-1, 1] == pytest.approx(3.0, abs=0.05)             # k = 3 from second.ssv
    np.testing.assert_array_equal(got, want)


@pytest.mark.skipif(not LAG.exists(), reason="run tools/build_fmus.py first")
def test_fmpy_runs_the_nested_system_as_cosim_does(tmp_path):
    """FMPy follows connections through the nested system's connectors itself (its
    names: pair.first.y); cosim flattens it (pair__first.y): the same bits (without
    the transformation, which FMPy does not apply)."""
    d = with_lag(NESTED, tmp_path)
    ssd = d / "SystemStructure.ssd"
    text = ssd.read_text()
    old = '<ssc:LinearTransformation factor="2.0" offset="0.5"/>'
    assert old in text
    ssd.write_text(text.replace(old, ""))
    archive = _zip(d, tmp_path / "nested.ssp")
    outputs = ["drive.y", "pair__first.y", "pair__second.y", "third.y"]
    got, want = _compare_runs(archive, archive, 1.0, 0.001, outputs, tmp_path / "cosim",
                              {o: o.replace("__", ".") for o in outputs})
    assert want[-1, 3] == pytest.approx(3.0, abs=0.1)              # k = 3 of pair.second
    np.testing.assert_array_equal(got, want)


@pytest.mark.skipif(not LAG.exists(), reason="run tools/build_fmus.py first")
def test_fmpy_runs_a_system_level_parameter_set_as_cosim_does(tmp_path):
    """All parameters in one set bound on the system, by hierarchical name (the form
    FMPy's runner takes): the same bits, and the same run as bound on the components."""
    ssd = _plain_lags(tmp_path)
    plain = _zip(ssd.parent, tmp_path / "components.ssp")
    text = ssd.read_text()
    start = text.index("<ssd:ParameterBindings>")
    end = text.index("</ssd:ParameterBindings>") + len("</ssd:ParameterBindings>")
    text = text[:start] + text[end:]                        # first's inline set
    text = text.replace('<ssd:ParameterBindings>\n          <ssd:ParameterBinding '
                        'source="second.ssv"/>\n        </ssd:ParameterBindings>', "")
    params = "".join(f'<ssv:Parameter name="{k}"><ssv:Real value="{v}"/></ssv:Parameter>'
                     for k, v in (("first.u", 1.0), ("first.T", 0.1), ("second.k", 3.0),
                                  ("second.T", 0.2)))
    text = text.replace('<ssd:System name="lags">', '<ssd:System name="lags"><ssd:Parameter'
                        'Bindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet '
                        f'version="1.0" name="all"><ssv:Parameters>{params}</ssv:Parameters>'
                        "</ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding>"
                        "</ssd:ParameterBindings>", 1)
    assert "ParameterBinding source" not in text and text.count("<ssd:ParameterBindings>") == 1
    ssd.write_text(text)
    archive = _zip(ssd.parent, tmp_path / "system_set.ssp")
    assert _cosim_reading(archive)[0] == _cosim_reading(plain)[0]
    got, want = _compare_runs(archive, archive, 1.0, 0.001, ["first.y", "second.y"],
                              tmp_path / "cosim")
    assert want[-1, 1] == pytest.approx(3.0, abs=0.05)
    np.testing.assert_array_equal(got, want)
