"""DC motor parameter sets (MODELS.md section 4) and loading them from files.

Keys and units: ``R_a`` (ohm), ``K_E`` (V/(rad/s)), ``K_f`` (N.m/(rad/s)),
``L_a`` (H), ``K_T`` (N.m/A), ``J_m`` (kg.m2). ``datasheet`` is the Faulhaber
3564 K024B; ``identified`` is the study's grey-box set (lumps gearhead and
pulley, not physical motor constants).
"""

from __future__ import annotations

import os

from cosim.errors import UserError

KEYS = ("R_a", "K_E", "K_f", "L_a", "K_T", "J_m")
UNITS = {"R_a": "ohm", "K_E": "V.s/rad", "K_f": "N.m.s/rad", "L_a": "H",
         "K_T": "N.m/A", "J_m": "kg.m2"}

DATASHEET = {"R_a": 1.2, "K_E": 0.02012, "K_f": 2.2918e-6, "L_a": 1.94e-4,
             "K_T": 20.12e-3, "J_m": 3.4e-6}
IDENTIFIED = {"R_a": 0.3915, "K_E": 0.0309, "K_f": 0.4611, "L_a": 0.0042,
              "K_T": 1.5120, "J_m": 0.00213}
SETS = {"datasheet": DATASHEET, "identified": IDENTIFIED}

# lower-case / descriptive aliases accepted in files
_ALIASES = {"r_a": "R_a", "ra": "R_a", "resistance": "R_a",
            "k_e": "K_E", "ke": "K_E",
            "k_f": "K_f", "kf": "K_f", "friction": "K_f",
            "l_a": "L_a", "la": "L_a", "inductance": "L_a",
            "k_t": "K_T", "kt": "K_T",
            "j_m": "J_m", "jm": "J_m", "j": "J_m", "inertia": "J_m"}


def normalize(params: dict, where: str = "motor parameters") -> dict:
    """Map aliases to the canonical keys and check all six are positive numbers."""
    out = {}
    for k, v in params.items():
        key = k if k in KEYS else _ALIASES.get(str(k).lower())
        if key is None:
            continue  # other entries (kp, ki, stds, fit ...) are ignored here
        try:
            if isinstance(v, bool):
                raise TypeError
            val = float(v)
        except (TypeError, ValueError):
            raise UserError(f"'{k}' must be a number, got {v!r}", where) from None
        if not val > 0 or val == float("inf"):
            raise UserError(f"'{k}' must be a finite number > 0, got {val}", where)
        out[key] = val
    missing = [k for k in KEYS if k not in out]
    if missing:
        raise UserError(f"missing motor parameter(s) {', '.join(missing)}; expected keys "
                        + ", ".join(f"{k} [{UNITS[k]}]" for k in KEYS), where)
    return out


def load_motor(spec: str) -> dict:
    """``'datasheet'``, ``'identified'`` or a JSON/YAML file of parameters.

    A file may hold the keys at top level or under ``parameters`` (as written by
    ``cosim identify motor --json``).
    """
    if spec in SETS:
        return dict(SETS[spec])
    if not os.path.exists(spec):
        raise UserError(f"motor parameter set or file not found; use "
                        f"{'|'.join(SETS)} or a JSON/YAML file", spec)
    from cosim.analysis.data import read_mapping_file
    data = read_mapping_file(spec, "motor parameters")
    return normalize(data, spec)
