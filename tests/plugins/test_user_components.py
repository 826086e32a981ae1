"""User component packages: the template examples/my_component/ installed (its
entry point declared in its pyproject, put on sys.path with a .dist-info of its own,
which importlib.metadata finds as it finds a pip-installed package) provides a type
used by a scenario locally, behind ``remote: true`` and exported as an FMU; types
named ``package.module:ClassName``; located errors for ones that do not import."""

import importlib.metadata
import math
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
import yaml

from cosim import registry
from cosim.cli import main
from cosim.errors import UserError
from cosim.observers import read_recording
from cosim.scenario import run_scenario

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "my_component"
SCENARIO = EXAMPLE / "scenarios" / "spring_decay.yaml"


def _install(site: Path, name: str, version: str, entry_points: dict[str, str]) -> None:
    """A .dist-info for distribution ``name`` in ``site`` (what pip writes, minus files)."""
    info = site / f"{name.replace('-', '_')}-{version}.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: {version}\n")
    lines = ["[cosim.components]", *(f"{k} = {v}" for k, v in entry_points.items())]
    (info / "entry_points.txt").write_text("\n".join(lines) + "\n")


@pytest.fixture
def site(tmp_path, monkeypatch):
    """The example package installed into a fresh site dir on sys.path and PYTHONPATH
    (so spawned ``cosim serve`` processes see it too)."""
    project = tomllib.loads((EXAMPLE / "pyproject.toml").read_text())["project"]
    site = tmp_path / "site"
    _install(site, project["name"], project["version"],
             project["entry-points"]["cosim.components"])
    for p in (str(EXAMPLE), str(site)):
        monkeypatch.syspath_prepend(p)
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(
        [str(site), str(EXAMPLE), *filter(None, [os.environ.get("PYTHONPATH")])]))
    registry.refresh()
    yield site
    monkeypatch.undo()
    for mod in [m for m in sys.modules if m == "my_component" or m.startswith("my_component.")]:
        del sys.modules[mod]
    registry.refresh()


def _decay(t, m=2.0, k=200.0, c=4.0, z0=0.1):
    wn, zeta = math.sqrt(k / m), c / (2 * math.sqrt(k * m))
    wd = wn * math.sqrt(1 - zeta ** 2)
    return z0 * math.exp(-zeta * wn * t) * (math.cos(wd * t)
                                            + zeta / math.sqrt(1 - zeta ** 2) * math.sin(wd * t))


def _scenario(tmp_path, name, **body):
    sc = yaml.safe_load(SCENARIO.read_text())
    sc["components"]["body"].update(body)
    f = tmp_path / f"{name}.yaml"
    f.write_text(yaml.safe_dump(sc, sort_keys=False))
    return f


def _type_line(f):
    """Where the body's type is in file ``f`` (the oracle for located errors)."""
    lines = f.read_text().splitlines()
    body = lines.index("  body:")
    n = next(i for i in range(body, len(lines)) if lines[i].strip().startswith("type:"))
    return f"{f}:{n + 1}: components.body.type"


def _run(f, out):
    s = run_scenario(f, out, plot=False)
    assert s["status"] == "completed", s["error"]
    return read_recording(out)


def test_not_installed_the_entry_point_type_is_unknown_with_a_located_error():
    if list(importlib.metadata.distributions(name="my-cosim-component")):
        pytest.skip("the example package is pip-installed in this environment")
    registry.refresh()
    with pytest.raises(UserError) as e:
        run_scenario(SCENARIO, None, plot=False)
    assert e.value.where == _type_line(SCENARIO)
    assert "unknown component type 'spring_mass'" in e.value.message


def test_cosim_list_shows_the_type_and_its_package(site, capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert "spring_mass (my-cosim-component): Mass-spring-damper in heave" in out
    assert "gain (cosim):" in out
    assert registry.provider("spring_mass") == "my-cosim-component"


def test_installed_type_runs_the_example_scenario_against_the_analytic_decay(site, tmp_path):
    rec = _run(SCENARIO, tmp_path / "local")
    t = rec["time"].to_numpy()
    z = rec["body.z"].to_numpy()
    assert len(t) == 2001 and t[-1] == 2.0
    assert max(abs(zi - _decay(ti)) for ti, zi in zip(t[::50], z[::50])) < 1e-9


def test_installed_type_behind_remote_true_gives_the_same_bits(site, tmp_path):
    local = _run(SCENARIO, tmp_path / "local")
    remote = _run(_scenario(tmp_path, "remote", remote=True), tmp_path / "remote")
    assert list(remote.columns) == list(local.columns)
    assert (remote.to_numpy() == local.to_numpy()).all()


def test_module_colon_class_type_needs_no_entry_point(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(EXAMPLE))
    registry.refresh()
    f = _scenario(tmp_path, "path", type="my_component.spring_mass:SpringMass")
    rec = _run(f, tmp_path / "out")
    assert rec["body.z"].iloc[-1] == pytest.approx(_decay(2.0), abs=1e-9)


@pytest.mark.parametrize("type_name, message", [
    ("no_such_pkg.spring:Spring",
     "cannot import module 'no_such_pkg.spring' for component type "
     "'no_such_pkg.spring:Spring': ModuleNotFoundError: No module named 'no_such_pkg'"),
    ("cosim.blocks:Nothing", "module 'cosim.blocks' has no 'Nothing'"),
    ("cosim.blocks:register", "is <function register"),
    (":Spring", "must be 'package.module:ClassName'"),
])
def test_bad_module_colon_class_is_a_located_error(tmp_path, type_name, message):
    f = _scenario(tmp_path, "bad", type=type_name)
    with pytest.raises(UserError) as e:
        run_scenario(f, None, plot=False)
    assert e.value.where == _type_line(f)
    assert message in e.value.message


def test_bad_module_colon_class_on_the_cli_exits_2(tmp_path, capsys):
    f = _scenario(tmp_path, "bad", type="no_such_pkg.spring:Spring")
    assert main(["run", str(f), "-o", str(tmp_path / "out"), "--no-plot"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {_type_line(f)}: cannot import module")


def test_a_broken_entry_point_is_named_in_list_and_located_in_a_scenario(site, tmp_path, capsys):
    _install(site, "broken-plugin", "1.0", {"bad_spring": "gone_module:Spring"})
    registry.refresh()
    assert main(["list"]) == 0
    captured = capsys.readouterr()
    assert "spring_mass (my-cosim-component)" in captured.out
    assert ("warning: bad_spring: cannot load component type 'bad_spring' from entry point "
            "'bad_spring = gone_module:Spring' of package 'broken-plugin': "
            "ModuleNotFoundError") in captured.err
    f = _scenario(tmp_path, "broken", type="bad_spring")
    with pytest.raises(UserError) as e:
        run_scenario(f, None, plot=False)
    assert e.value.where == _type_line(f)
    assert "package 'broken-plugin'" in e.value.message


def test_two_packages_claiming_one_name_is_an_error_naming_both(site, tmp_path):
    _install(site, "other-plugin", "2.0", {"spring_mass": "other.mod:Spring"})
    registry.refresh()
    with pytest.raises(KeyError) as e:
        registry.lookup("spring_mass")
    assert "provided twice" in e.value.args[0]
    assert "'my-cosim-component'" in e.value.args[0] and "'other-plugin'" in e.value.args[0]


def test_an_entry_point_cannot_shadow_a_builtin(site):
    _install(site, "shadow-plugin", "1.0", {"gain": "my_component.spring_mass:SpringMass"})
    registry.refresh()
    assert registry.lookup("gain").__module__ == "cosim.blocks"


def test_the_example_package_own_tests_pass(site):
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                        str(EXAMPLE / "tests")], cwd=EXAMPLE, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "4 passed" in r.stdout


def test_installed_type_exported_as_an_fmu_runs_without_the_package(site, tmp_path):
    """``cosim fmu export spring_mass``: the FMU carries the package's module, so a
    process that cannot import my_component runs it, with the native run's bits."""
    fmu = tmp_path / "spring_mass.fmu"
    assert main(["fmu", "export", "spring_mass", "-o", str(fmu)]) == 0
    local = _run(SCENARIO, tmp_path / "local")
    sc = yaml.safe_load(SCENARIO.read_text())
    sc["components"]["body"] = {"fmu": str(fmu), "parameters": sc["components"]["body"]["parameters"]}
    f = tmp_path / "fmu.yaml"
    f.write_text(yaml.safe_dump(sc, sort_keys=False))
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    probe = subprocess.run([sys.executable, "-c", "import my_component"], env=env, cwd=tmp_path,
                           capture_output=True)
    assert probe.returncode != 0                       # the package really is absent there
    r = subprocess.run([sys.executable, "-m", "cosim.cli", "run", str(f), "-o",
                        str(tmp_path / "fmu"), "--no-plot"], env=env, cwd=tmp_path,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    via_fmu = read_recording(tmp_path / "fmu")
    assert list(via_fmu.columns) == list(local.columns)
    assert (via_fmu.to_numpy() == local.to_numpy()).all()
