"""libcosim (libcosimpy) as the oracle of the system-file tests (a uniquely named module)."""

import numpy as np
import pytest


def run_libcosim(kind: str, folder, watch, steps: int = 1000) -> np.ndarray:
    """``steps`` fixed steps of libcosim loading the system in ``folder`` (``kind``:
    "ssp" or "osp"); one row per step of the real values ``watch`` = [(slave, vr)]."""
    lc = pytest.importorskip("libcosimpy.CosimExecution")
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    log_output_level(CosimLogLevel.ERROR)
    ex = (lc.CosimExecution.from_ssp_file(ssp_path=str(folder)) if kind == "ssp"
          else lc.CosimExecution.from_osp_config_file(osp_path=str(folder)))
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    idx = {s.name.decode(): s.index for s in ex.slave_infos()}
    rows = []
    for _ in range(steps):
        assert ex.step(1)
        rows.append([obs.last_real_values(idx[n], [vr])[0] for n, vr in watch])
    assert ex.status().current_time == steps * 1_000_000      # the files' 1 ms step
    return np.array(rows)
