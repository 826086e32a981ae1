"""``cosim export ssp`` of scenarios with native components: each native type becomes
one pythonfmu FMU (``cosim fmu export``: the same class and compiled kernels) in the
archive, so the shipped main job round-trips bit for bit; libcosim runs the archive."""

import zipfile
from pathlib import Path

import numpy as np
import pytest
import yaml

from cosim.cli import main
from cosim.errors import UserError
from cosim.observers import read_recording
from cosim.scenario import run_scenario
from cosim.ssp import scenario_data
from cosim.ssp_export import companion_scenario, export_ssp
from ssp_testdata import CASE1, line_of
from libcosim_runs import run_libcosim

pytest.importorskip("pythonfmu")


def _run(path, out):
    s = run_scenario(path, out, plot=False)
    assert s["status"] == "completed", s["error"]
    return s, read_recording(out)




@pytest.mark.slow
def test_case1_lookup_round_trips_through_ssp_bit_for_bit(case1_export, tmp_path):
    """The main job (20 s, Gauss-Seidel with an order, noise with a seed, safety limits,
    expectations) exported and run back from the companion scenario: same recording
    bits, same expectation values."""
    archive, back, _ = case1_export
    with zipfile.ZipFile(archive) as z:
        assert sorted(z.namelist()) == ["SystemStructure.ssd"] + sorted(
            f"resources/{t}.fmu" for t in ("wave_sine", "lookup_mooring", "motor_winch",
                                           "heave_vessel", "force_ring", "force_observer",
                                           "force_controller"))
    original = yaml.safe_load(CASE1.read_text())
    assert scenario_data(archive)["description"] == original["description"].strip()
    companion = yaml.safe_load(back.read_text())
    assert companion["system"] == archive.name
    assert {"components", "connections", "stop"}.isdisjoint(companion)
    assert {"safety", "record", "expect", "plot"} <= set(companion)
    sa, a = _run(CASE1, tmp_path / "native")
    sb, b = _run(back, tmp_path / "ssp")
    assert list(a.columns) == list(b.columns) and len(a) == 20001
    assert (a.to_numpy() == b.to_numpy()).all()
    assert [o["value"] for o in sa["expectations"]] == [o["value"] for o in sb["expectations"]]
    assert sb["exit_code"] == 0 and len(sb["expectations"]) == 3
    assert a["vessel.T"].std() > 0.5                                  # it does something


def test_a_data_file_travels_in_the_archive(tmp_path, capsys):
    """case1_moordyn: a live MoorDyn line (its line file) and a lookup table (its CSV),
    both relative to the scenario, go into the archive (its run back is in
    test_every_shipped_scenario_round_trips)."""
    case = CASE1.parent / "case1_moordyn.yaml"
    archive = tmp_path / "moordyn.ssp"
    assert main(["export", "ssp", str(case), "-o", str(archive)]) == 0
    err = capsys.readouterr().err
    with zipfile.ZipFile(archive) as z:
        names = z.namelist()
        line = z.read("resources/data/mooring/fpso_line.txt")
    assert line == (CASE1.parent / "mooring" / "fpso_line.txt").read_bytes()
    for member, key in (("resources/data/mooring/fpso_line.txt", "mooring"),
                        ("resources/data/table/mooring_table_moordyn_1to70.csv", "table")):
        assert member in names
        assert (f"{case}:{line_of(case, f'  {key}:') + 2}: components.{key}.parameters.file: "
                f"{Path(member).name} travels in the archive as {member}") in err
    assert scenario_data(archive)["components"]["mooring"]["parameters"]["file"].endswith(
        "/resources/data/mooring/fpso_line.txt")


SHIPPED = sorted(p.stem for p in CASE1.parent.glob("*.yaml") if p != CASE1)  # CASE1: above
REFUSED = {"case1_hil": "rig"}      # a device behind a bridge


@pytest.mark.slow
@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_scenario_round_trips(name, tmp_path):
    """Each shipped scenario exported with its companion and run back for its first
    0.5 s gives the same bits (the 100 Hz ones with sampled components too); the
    one with a device is refused, located at it."""
    case = CASE1.parent / f"{name}.yaml"
    archive = tmp_path / f"{name}.ssp"
    if name in REFUSED:
        with pytest.raises(UserError) as e:
            export_ssp(case, archive)
        assert e.value.where.endswith(f"components.{REFUSED[name]}")
        assert "remote and proxy components have no SSP form" in e.value.message
        return
    export_ssp(case, archive)
    back = companion_scenario(case, archive, tmp_path / "back.yaml")
    a = run_scenario(case, tmp_path / "native", until=0.5, plot=False)
    b = run_scenario(back, tmp_path / "ssp", until=0.5, plot=False)
    assert a["status"] == b["status"] == "completed", (a["error"], b["error"])
    ra, rb = read_recording(tmp_path / "native"), read_recording(tmp_path / "ssp")
    assert list(ra.columns) == list(rb.columns) and len(ra) > 1
    assert (ra.to_numpy() == rb.to_numpy()).all()


def test_what_ssp_cannot_carry_is_a_located_note(case1_export):
    _, _, notes = case1_export
    for key in ("safety", "record", "expect", "plot"):
        line = line_of(CASE1, f"{key}:")
        assert f"note: {CASE1}:{line}: {key}: has no SSP form; it stays in the scenario YAML" \
            in notes
    assert f"note: {CASE1}:{line_of(CASE1, 'algorithm:')}: algorithm: other tools" in notes


def test_one_fmu_per_native_type_with_parameters_per_instance(tmp_path):
    """Two gains share one exported FMU; each instance gets its own k (y = k u exactly,
    the oracle), and the run back equals the native run."""
    sc = {"name": "gains", "stop": 0.1, "base_step": 0.01, "algorithm": "jacobi",
          "components": {"ref": {"type": "zoh_sine", "parameters": {
                             "amplitude": 2.0, "period": 0.08, "sample_time": 0.01}},
                         "g1": {"type": "gain", "parameters": {"k": 3.0}},
                         "g2": {"type": "gain", "parameters": {"k": -0.5}}},
          "connections": ["ref.y -> g1.u", "g1.y -> g2.u"],
          "record": {"format": "csv"}}
    f = tmp_path / "gains.yaml"
    f.write_text(yaml.safe_dump(sc, sort_keys=False))
    export_ssp(f, tmp_path / "gains.ssp")
    with zipfile.ZipFile(tmp_path / "gains.ssp") as z:
        assert sorted(z.namelist()) == ["SystemStructure.ssd", "resources/gain.fmu",
                                        "resources/zoh_sine.fmu"]
    _, native = _run(f, tmp_path / "native")
    _, back = _run(tmp_path / "gains.ssp", tmp_path / "ssp")
    assert (native.to_numpy() == back.to_numpy()).all()
    ref, g1, g2 = (back[c].to_numpy() for c in ("ref.y", "g1.y", "g2.y"))
    assert np.ptp(ref) > 1.0
    np.testing.assert_array_equal(g1[1:], 3.0 * ref[:-1])     # Jacobi: one step behind
    np.testing.assert_array_equal(g2[1:], -0.5 * g1[:-1])


def test_libcosim_runs_the_exported_main_job_as_cosim_runs_it_with_jacobi(tmp_path):
    """libcosim (fixed step = Jacobi) runs the exported case 1 rig, pythonfmu FMUs in
    its own threads, to rtol 1e-9 of cosim's Jacobi run of the same scenario (2 s)."""
    from fmpy import read_model_description
    sc = yaml.safe_load(CASE1.read_text())
    for key in ("plot", "expect", "safety", "order"):
        del sc[key]
    sc.update(algorithm="jacobi", stop=2.0)
    f = tmp_path / "case1_jacobi.yaml"
    f.write_text(yaml.safe_dump(sc, sort_keys=False))
    export_ssp(f, tmp_path / "case1.ssp")
    with zipfile.ZipFile(tmp_path / "case1.ssp") as z:
        z.extractall(tmp_path / "unpacked")
    watch = [("vessel", "heave_vessel", "T"), ("winch", "motor_winch", "speed"),
             ("ctrl", "force_controller", "u"), ("ring", "force_ring", "f_meas"),
             ("observer", "force_observer", "f_hat"), ("mooring", "lookup_mooring", "f_ref")]
    vrs = [(c, {v.name: v.valueReference for v in read_model_description(
        str(tmp_path / "unpacked" / "resources" / f"{t}.fmu")).modelVariables}[n])
        for c, t, n in watch]
    ref = run_libcosim("ssp", tmp_path / "unpacked", vrs, steps=2000)
    _, rec = _run(f, tmp_path / "cosim")
    got = rec[[f"{c}.{n}" for c, _, n in watch]].to_numpy()[1:]
    assert (np.ptp(ref, axis=0) > [1.0, 100.0, 1.0, 1.0, 1.0, 1.0]).all()
    np.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-9)


def test_a_type_that_cannot_become_an_fmu_is_located(tmp_path, capsys):
    sc = {"stop": 0.1, "base_step": 0.01, "components": {"g": {"type": "no_such_type"}}}
    f = tmp_path / "bad.yaml"
    f.write_text(yaml.safe_dump(sc, sort_keys=False))
    assert main(["export", "ssp", str(f), "-o", str(tmp_path / "x.ssp")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {f}:{line_of(f, 'type: no_such_type')}: "
                          "components.g.type: cannot export type 'no_such_type' as an FMU")
    assert not (tmp_path / "x.ssp").exists()


def test_a_component_step_and_sampling_are_annotations_read_back(tmp_path):
    """A component's step as the OSP step size hint, sampling and the computation
    delay as cosim's annotation; a remote component is refused."""
    sc = {"stop": 0.1, "base_step": 0.01,
          "components": {"g": {"type": "gain", "step": 0.02},
                         "s1": {"type": "gain", "step": 0.05, "sampled": True,
                                "computation_delay": "sample"},
                         "s2": {"type": "gain", "step": 0.05, "sampled": True,
                                "computation_delay": 0.01}}}
    f = tmp_path / "step.yaml"
    f.write_text(yaml.safe_dump(sc, sort_keys=False))
    export_ssp(f, tmp_path / "x.ssp")
    comps = scenario_data(tmp_path / "x.ssp")["components"]
    assert {n: {k: c.get(k) for k in ("step", "sampled", "computation_delay")}
            for n, c in comps.items()} == {
        "g": {"step": 0.02, "sampled": None, "computation_delay": None},
        "s1": {"step": 0.05, "sampled": True, "computation_delay": "sample"},
        "s2": {"step": 0.05, "sampled": True, "computation_delay": 0.01}}
    sc["components"]["g"]["remote"] = True
    f.write_text(yaml.safe_dump(sc, sort_keys=False))
    with pytest.raises(UserError) as e:
        export_ssp(f, tmp_path / "y.ssp")
    assert "have no SSP form" in e.value.message and e.value.where.endswith("components.g")
