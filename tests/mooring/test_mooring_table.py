"""``cosim mooring table``: the lookup table made from the live MoorDyn line gives the
live line's force back for the motion that made it, and not for another motion."""

import math

import numpy as np
import pytest

from cosim import registry
from cosim.cli import main
from cosim.models.mooring import read_table

from mooring_helpers import LINE, make

AMP, PERIOD = 0.057, 1.55


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    path = tmp_path_factory.mktemp("table") / "t.csv"
    assert main(["mooring", "table", str(LINE), "-o", str(path)]) == 0
    return path


def _live_vs_lookup(table, amp, period, n=400):
    """Max |lookup - live| over the 4th period (all of it, and where |heave| < 0.9 amp)
    and the live swing, model scale."""
    live = make("moordyn_mooring")
    look = registry.create("lookup_mooring", "lk", {"file": str(table)})
    look.setup_experiment(0.0)
    look.enter_initialization_mode()
    look.exit_initialization_mode()

    dt = period / n
    err, inner, f = [], [], []
    for k in range(4 * n):
        t = (k + 1) * dt
        live.heave = look.heave = amp * math.sin(2 * math.pi * t / period)
        look.heave_rate = amp * 2 * math.pi / period * math.cos(2 * math.pi * t / period)
        live.do_step(k * dt, dt)
        look.do_step(k * dt, dt)
        if k >= 3 * n:
            err.append(abs(look.f_ref - live.f_ref))
            if abs(live.heave) < 0.9 * amp:
                inner.append(err[-1])
            f.append(live.f_ref)
    live.free()
    return max(err), max(inner), max(f) - min(f)


def test_table_reproduces_the_live_line_for_its_motion(table):
    """Within 1 % of the swing away from the crest and trough; near them the force is
    a square-root function of heave (heave is flat in time, the force is not), which
    linear interpolation on 41 points misses by up to 4 %; the study's table too."""
    err, inner, swing = _live_vs_lookup(table, AMP, PERIOD)
    assert swing > 3.0
    assert inner < 0.01 * swing, (inner, swing)
    assert err < 0.05 * swing, (err, swing)


def test_table_is_wrong_for_another_motion(table):
    """Half the amplitude: the live force loop shrinks, the table still plays the big one."""
    err, inner, swing = _live_vs_lookup(table, AMP / 2, PERIOD)
    assert inner > 0.2 * swing, (inner, swing)


def test_table_file_says_what_made_it(table):
    head = table.read_text().splitlines()[0]
    assert "fpso_line.txt" in head and "0.057 m / 1.55 s" in head and "1:70" in head
    h, up, down = read_table(table)
    assert len(h) == 41 and h[0] == pytest.approx(-AMP) and h[-1] == pytest.approx(AMP)
    assert up[0] == pytest.approx(down[0]) and up[-1] == pytest.approx(down[-1])
    assert np.mean(np.subtract(up, down)) > 0.5     # hysteresis: rising pulls harder


def test_shipped_moordyn_table_is_the_commands_output(table):
    from cosim.models.mooring import DEFAULT_TABLE
    ours = DEFAULT_TABLE.with_name("mooring_table_moordyn_1to70.csv")
    assert ours.read_text() == table.read_text()


def test_bad_line_file_exit_2(tmp_path, capsys):
    assert main(["mooring", "table", str(tmp_path / "none.txt"), "-o",
                 str(tmp_path / "t.csv")]) == 2
    assert "none.txt: cannot read the line file" in capsys.readouterr().err
