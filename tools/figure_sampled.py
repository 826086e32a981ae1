"""The figure comparing the 1 kHz and 100 Hz force loops (docs/figures/sampled_100hz.png).

For case 1 and case 2: the 1 kHz scenario, its 100 Hz version (controller and
observer sampled, no computation delay) and the same 100 Hz loop with one sample
of computation delay (what a causal publish of the slower components gives), the
true line tension around one 1.4 N reference step. Prints each run's settling time
of that step (2 % band for case 1, 5 % for case 2) as JSON.

    python tools/figure_sampled.py [OUT.png]
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
CASES = {   # title: (1 kHz scenario, 100 Hz scenario, step window s, band)
    "case 1": ("case1_steps", "case1_100hz", (3.95, 4.45), 0.02),
    "case 2": ("case2_mass", "case2_100hz", (3.9, 5.2), 0.05),
}


def frame(name: str, tmp: Path, until: float, delay=None):
    """The recording of scenario ``name`` up to ``until`` s (a sampled component's
    computation delay replaced by ``delay`` if given)."""
    from cosim.observers import MemoryRecorder
    from cosim.scenario import run_scenario
    path = ROOT / "scenarios" / f"{name}.yaml"
    if delay is not None:
        data = yaml.safe_load(path.read_text())
        for spec in data["components"].values():
            if spec.get("sampled"):
                spec["computation_delay"] = delay
        path = tmp / f"{name}_delay.yaml"
        path.write_text(yaml.safe_dump(data))
    mem = MemoryRecorder(["ref.y", "vessel.T"])
    s = run_scenario(path, tmp / f"{name}_{delay}", until=until, plot=False, observers=(mem,))
    if s["status"] != "completed":
        raise SystemExit(f"{name}: {s['error']}")
    return mem.frame()


def main(argv: list[str]) -> int:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from cosim.metrics import settling_time
    out = Path(argv[0]) if argv else ROOT / "docs" / "figures" / "sampled_100hz.png"
    fig, axes = plt.subplots(1, len(CASES), figsize=(11, 4))
    report = {}
    with tempfile.TemporaryDirectory() as d:
        for ax, (title, (fast, slow, (t0, t1), band)) in zip(axes, CASES.items()):
            runs = {"1 kHz": frame(fast, Path(d), t1),
                    "100 Hz, sampled (no delay)": frame(slow, Path(d), t1),
                    "100 Hz, one sample of delay": frame(slow, Path(d), t1, "sample")}
            report[title] = {}
            kp = {n: yaml.safe_load((ROOT / "scenarios" / f"{n}.yaml").read_text())
                  ["components"]["ctrl"]["parameters"]["kp"] for n in (fast, slow)}
            for label, f in runs.items():
                w = f[(f.time >= t0) & (f.time <= t1)]
                ts = settling_time(w.time.to_numpy(), w["vessel.T"].to_numpy(),
                                   w["ref.y"].to_numpy(), band=band)
                report[title][label] = ts
                gain = kp[fast if label == "1 kHz" else slow]
                ax.plot(w.time, w["vessel.T"], label=f"{label}, kp {gain}: settles in {ts:.3f} s")
            ax.step(w.time, w["ref.y"], "k--", where="post", label="reference")
            ax.set(title=f"{title}: line tension after a step ({band:.0%} band)",
                   xlabel="time [s]", ylabel="N")
            ax.legend(fontsize=7)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    print(json.dumps({"figure": str(out), "settling_time_s": report}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
