"""Inconsistent parameters and bad table files: a ValueError naming the key (and the
file and line), which ``cosim validate`` reports as a located error with exit 2 - not
an internal error, and not a failure only once the run has started."""

import math

import pytest
import yaml

from cosim import registry
from cosim.models.mooring import read_table

cli = pytest.importorskip("cosim.cli")


@pytest.mark.parametrize("type_name, params, message", [
    ("heave_vessel", {"m": -1.0}, "m must be >= 0"),
    ("heave_vessel", {"c_line": -1.0}, "c_line must be >= 0"),
    ("heave_vessel", {"k1": 0.0}, "k1 must be > 0"),
    ("heave_vessel", {"x0": math.nan}, "x0 must be a finite number"),  # gave NaN outputs
    ("force_observer", {"m": -1.0}, "m must be >= 0"),
    ("force_observer", {"omega_o": -2.0}, "omega_o must be >= 0"),   # unstable observer
    ("motor_winch", {"drive_kp": -1.0}, "drive_kp must be >= 0"),     # unstable drive
    ("motor_winch", {"drive_ki": -1.0}, "drive_ki must be >= 0"),
    ("motor_winch", {"K_E": -1.0}, "K_E must be >= 0"),
    ("motor_winch", {"Kp_target": math.inf}, "Kp_target must be a finite number"),
    ("force_ring", {"seed": -1}, "seed must be >= 0"),   # numpy failed at initialization
    ("force_ring", {"noise_std": -0.1}, "noise_std must be >= 0"),
    ("force_controller", {"tu_filter": -1.0}, "tu_filter must be >= 0"),
    ("force_controller", {"kp": math.nan}, "kp must be a finite number"),
])
def test_bad_parameter_named(type_name, params, message):
    with pytest.raises(ValueError, match=message):
        registry.create(type_name, "c", params)


def _table(tmp_path, text, name="t.csv"):
    p = tmp_path / name
    p.write_bytes(text) if isinstance(text, bytes) else p.write_text(text)
    return str(p)


def test_mooring_table_errors_name_file_and_line(tmp_path):
    with pytest.raises(ValueError, match=r"file: .*nope.csv: data file not found"):
        read_table(str(tmp_path / "nope.csv"))          # was FileNotFoundError
    with pytest.raises(ValueError, match="is a directory"):
        read_table(str(tmp_path))                        # was IsADirectoryError
    p = _table(tmp_path, "heave,force_up\n0,1\n1,2\n")
    with pytest.raises(ValueError, match="missing column.*'force_rising'.*the file has: "
                                         "heave, force_up"):
        read_table(p)
    p = _table(tmp_path, "# c\nheave,force_rising,force_falling\n0,1,1\n1,abc,2\n")
    with pytest.raises(ValueError, match=f"{p}:4: column 'force_rising' needs a number"):
        read_table(p)                                    # had no file or line
    p = _table(tmp_path, "heave,force_rising,force_falling\n0,1,1\n1,2\n")
    with pytest.raises(ValueError, match=f"{p}:3: 2 field"):
        read_table(p)                                    # was a TypeError on None
    p = _table(tmp_path, "heave,force_rising,force_falling\n0,1,1\n0,2,2\n")
    with pytest.raises(ValueError, match=f"{p}:3: 'heave' must be strictly increasing"):
        read_table(p)
    p = _table(tmp_path, bytes(range(256)), "b.csv")
    with pytest.raises(ValueError, match="binary"):
        read_table(p)                                    # was 'utf-8'


def test_wave_file_errors(tmp_path):
    with pytest.raises(ValueError, match="file: .*none.csv: data file not found"):
        registry.create("wave_sine", "w", {"file": str(tmp_path / "none.csv")})
    p = _table(tmp_path, "time,z\n0,0.5\n1,x\n")
    with pytest.raises(ValueError, match=f"{p}:3: column 'z' needs a number"):
        registry.create("wave_sine", "w", {"file": p})
    p = _table(tmp_path, "time,z\n0,0.5\n1,0.6\n0.5,0.4\n", "order.csv")
    with pytest.raises(ValueError, match=f"{p}:4: 'time' must be strictly increasing"):
        registry.create("wave_sine", "w", {"file": p})
    p = _table(tmp_path, "# record\ntime,z\n0,0.5\n\n1,0.6\n", "ok.csv")
    w = registry.create("wave_sine", "w", {"file": p})
    assert w._t == [0.0, 1.0] and w._z == [0.5, 0.6]


def _scenario(tmp_path, comp, key, value):
    d = {"stop": 0.01, "base_step": 0.001,
         "components": {"wave": {"type": "wave_sine"},
                        "mooring": {"type": "lookup_mooring"},
                        "ring": {"type": "force_ring", "parameters": {"seed": 1}}},
         "connections": ["wave.heave -> mooring.heave", "wave.heave_rate -> mooring.heave_rate",
                         "mooring.f_ref -> ring.f"]}
    d["components"][comp].setdefault("parameters", {})[key] = value
    p = tmp_path / "s.yaml"
    p.write_text(yaml.safe_dump(d, sort_keys=False))
    return str(p)


@pytest.mark.parametrize("comp, key, value, message", [
    ("mooring", "file", "nosuch.csv", "data file not found"),     # was internal error
    ("wave", "file", ".", "is a directory"),                       # was internal error
    ("ring", "seed", -1, "seed must be >= 0"),                     # failed only at run time
    ("wave", "period", 0.0, "period must be > 0"),
])
def test_validate_names_line_and_key(tmp_path, capsys, comp, key, value, message):
    p = _scenario(tmp_path, comp, key, value)
    assert cli.main(["validate", p]) == 2
    err = capsys.readouterr().err
    assert "internal error" not in err and "Traceback" not in err, err
    assert err.startswith(f"error: {p}:") and f"components.{comp}" in err
    assert message in err and key in err


# -- parameters set after creation (exported FMU, remote server) ---------------------
def _init_with(type_name, created, later):
    comp = registry.create(type_name, "c", created)
    comp.setup_experiment(0.0)
    comp.enter_initialization_mode()
    comp.set(later)
    comp.exit_initialization_mode()
    return comp


@pytest.mark.parametrize("type_name", ["motor_winch", "force_observer"])
def test_parameter_set_changed_after_creation_takes_effect(type_name):
    from cosim.models.drive import PARAMETER_SETS
    ident = PARAMETER_SETS["identified"]
    # the datasheet values filled in at creation used to stay (NaN was gone)
    c = _init_with(type_name, {}, {"parameter_set": "identified"})
    assert (c.R_a, c.J_m, c.shaft_ratio) == (ident["R_a"], ident["J_m"], ident["shaft_ratio"])
    # explicit values are kept, given at creation or later
    c = _init_with(type_name, {"R_a": 2.0}, {"parameter_set": "identified", "K_T": 0.5})
    assert (c.R_a, c.K_T, c.L_a) == (2.0, 0.5, ident["L_a"])


def test_ring_calibration_file_set_after_creation_takes_effect(tmp_path):
    p = tmp_path / "cal.csv"
    p.write_text("voltage_mV,force_N\n0,1\n1000,3\n2000,5\n")
    c = _init_with("force_ring", {}, {"calibration_file": str(p)})
    assert c.slope == pytest.approx(2.0) and c.intercept == pytest.approx(1.0)
    c = _init_with("force_ring", {"slope": -10.0}, {"calibration_file": str(p)})
    assert c.slope == -10.0 and c.intercept == pytest.approx(1.0)
