"""An FMU's own parameter errors are located at the scenario key."""

from cosim.cli import main


def test_unknown_fmu_parameter_points_at_its_key(tmp_path, fmu_dir, capsys):
    p = tmp_path / "s.yaml"
    p.write_text(f"stop: 1.0\nbase_step: 0.001\ncomponents:\n  w:\n"
                 f"    fmu: {fmu_dir / 'motor_winch.fmu'}\n    parameters:\n      nosuch: 1\n")
    assert main(["validate", str(p)]) == 2
    err = capsys.readouterr().err
    assert "s.yaml:7: components.w.parameters.nosuch" in err and "no variable 'nosuch'" in err
