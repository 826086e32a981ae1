"""An FMU's own parameter errors are located at the scenario key."""

from cosim.cli import main


def test_unknown_fmu_parameter_points_at_its_key(tmp_path, fmu_dir, capsys):
    p = tmp_path / "s.yaml"
    p.write_text(f"stop: 1.0\nbase_step: 0.001\ncomponents:\n  w:\n"
                 f"    fmu: {fmu_dir / 'motor_winch.fmu'}\n    parameters:\n      nosuch: 1\n")
    assert main(["validate", str(p)]) == 2
    err = capsys.readouterr().err
    assert "s.yaml:7: components.w.parameters.nosuch" in err and "no variable 'nosuch'" in err


def test_a_shipped_fmu_not_built_yet_says_exactly_how_to_build_it(tmp_path, capsys):
    """A checkout's fmus/build/lag.fmu missing: the message is a command that works."""
    import shutil
    from cosim.fmi.build import FMU_SRC
    fmus = tmp_path / "fmus"
    shutil.copytree(FMU_SRC / "common", fmus / "common")
    shutil.copytree(FMU_SRC / "lag", fmus / "lag")
    p = tmp_path / "s.yaml"
    p.write_text("stop: 0.01\nbase_step: 0.001\ncomponents:\n  a:\n"
                 "    fmu: fmus/build/lag_fmi3.fmu\n")
    assert main(["validate", str(p)]) == 2
    err = capsys.readouterr().err
    assert "s.yaml:5: components.a.fmu" in err and "FMU file not found" in err
    command = err.split("build it with `")[1].split("`")[0]
    assert command == f"cosim fmu build lag -o {fmus / 'build'}"
    assert main(command.split()[1:]) == 0          # exactly that command builds it
    capsys.readouterr()
    assert main(["validate", str(p)]) == 0


def test_a_missing_fmu_elsewhere_gets_no_build_hint(tmp_path, capsys):
    p = tmp_path / "s.yaml"
    p.write_text("stop: 0.01\nbase_step: 0.001\ncomponents:\n  a:\n    fmu: build/lag.fmu\n")
    assert main(["validate", str(p)]) == 2
    err = capsys.readouterr().err
    assert "FMU file not found" in err and "cosim fmu build" not in err
