"""A hostile scenario generator: seeded mutations of the shipped scenarios.

Mutations of the parsed files (numbers: nan, inf, huge, negative, zero; types;
deleted, added and duplicated keys and list items; references to unknown
components and variables, wildcards; deep nesting) and of their text and bytes
(other encodings, stray bytes, truncation, duplicated or deleted lines, tabs,
alias bombs, recursive and undefined aliases). Every file goes through the
library's validate in this process: it must pass or raise a UserError that
names the file (the CLI's exit 0 or 2), never anything else (exit 70), never
hang. A sample is also run, in process, for a few steps: never exit 70, and
never exit 2 for a file that validated.
Deterministic: one seed.
"""

import copy
import random
import shutil
import signal
import traceback
from pathlib import Path

import pytest
import yaml

from cosim.cli import main
from cosim.errors import UserError
from cosim.scenario import load, validate

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = sorted((ROOT / "scenarios").glob("*.yaml"))
N_FILES = 3000
N_RUNS = 40
SEED = 20261216
HANG_S = 20.0       # one validate taking this long is a hang (they take milliseconds)
DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)

HOSTILE = [float("nan"), float("inf"), -float("inf"), 1e300, -1e300, 10**30, -(10**30), -1,
           -0.001, 0, 0.0, 1e-12, 1e-300, 2**63, "", " ", "abc", "1e400", "nan", None, True,
           False, [], {}, [1, 2, 3], {"a": 1}, "x" * 2000, "1.2.3", "ghost.y", "*", ".*",
           "a.b.c", "é∂ø", "\u202e", "0x10", "-> ->", [[[[]]]]]
KEYS = ["stop", "start", "base_step", "step", "type", "fmu", "parameters", "remote_x",
        "variables", "at", "when", "window", "signals", "extra", "<<", "1", "true"]
SIGNAL_EDITS = ["ghost.y", "{c}.nope", "{c}.*", "*", "{c}.", ".{v}", "{c}.{v}.{v}", "{c}..{v}",
                "{c}.{v} > 1.2.3", "{c}.{v} >", ""]


def _paths(node, prefix=()):
    """Every key path in a parsed scenario (dict keys and list indices)."""
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, prefix + (i,))


def _get(node, path):
    for k in path:
        node = node[k]
    return node


def _deep(depth, leaf=1):
    for _ in range(depth):
        leaf = [leaf]
    return leaf


def mutate_data(rng: random.Random, data: dict) -> tuple[dict, str]:
    data = copy.deepcopy(data)
    paths = [p for p in _paths(data) if p]
    path = rng.choice(paths)
    parent, key = _get(data, path[:-1]), path[-1]
    kind = rng.choice(["value", "value", "value", "delete", "add", "signal", "signal",
                       "duplicate", "type", "nest"])
    if kind == "value":
        parent[key] = rng.choice(HOSTILE)
    elif kind == "delete":
        del parent[key]
    elif kind == "add":
        target = _get(data, rng.choice([()] + [p for p in paths
                                              if isinstance(_get(data, p), dict)]))
        target[rng.choice(KEYS)] = rng.choice(HOSTILE[:20])
    elif kind == "signal":
        strings = [p for p in paths if isinstance(_get(data, p), str) and "." in _get(data, p)]
        if strings:
            path = rng.choice(strings)
            parent, key = _get(data, path[:-1]), path[-1]
            comp, _, var = parent[key].partition(".")
            parent[key] = rng.choice(SIGNAL_EDITS).format(c=comp.strip(), v=var.split()[0]
                                                          if var.split() else "y")
    elif kind == "duplicate":
        lists = [p for p in _paths(data) if isinstance(_get(data, p), list) and _get(data, p)]
        if lists:
            items = _get(data, rng.choice(lists))
            items.append(copy.deepcopy(rng.choice(items)))
    elif kind == "type":
        v = parent[key]
        parent[key] = (list(v.values()) if isinstance(v, dict) else
                       {str(i): x for i, x in enumerate(v)} if isinstance(v, list) else [v])
    else:
        parent[key] = _deep(rng.choice([10, 63, 64, 65, 200]))
    return data, f"{kind} at {'.'.join(map(str, path))}"


BOMB = "lol0: &l0 [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"lol{i}: &l{i} [{', '.join([f'*l{i - 1}'] * 10)}]\n" for i in range(1, 9))


def mutate_text(rng: random.Random, text: str) -> tuple[bytes, str]:
    lines = text.splitlines(keepends=True)
    kind = rng.choice(["latin-1", "utf-16", "bytes", "truncate", "nul", "bom", "dup line",
                       "del line", "indent", "tab", "bomb", "recursive", "undefined alias",
                       "deep text", "anchor reuse"])
    i = rng.randrange(len(lines))
    if kind == "latin-1":
        return ("# d\xe9but\n" + text).encode("latin-1", "replace"), kind
    if kind == "utf-16":
        return text.encode(rng.choice(["utf-16", "utf-16-le", "utf-32"])), kind
    raw = text.encode()
    if kind == "bytes":
        k = rng.randrange(len(raw))
        return raw[:k] + bytes(rng.randrange(256) for _ in range(rng.randint(1, 4))) + raw[k:], kind
    if kind == "truncate":
        return raw[:rng.randrange(len(raw))], kind
    if kind == "nul":
        k = rng.randrange(len(raw))
        return raw[:k] + b"\x00" + raw[k:], kind
    if kind == "bom":
        return b"\xef\xbb\xbf" + raw, kind
    if kind == "dup line":
        lines.insert(i, lines[i])
    elif kind == "del line":
        del lines[i]
    elif kind == "indent":
        lines[i] = rng.choice([" ", "   ", ""]) + lines[i].lstrip(" " if rng.random() < .5 else "")
    elif kind == "tab":
        lines[i] = "\t" + lines[i]
    elif kind == "bomb":
        lines.append(BOMB + "x-bomb: *l8\n")
    elif kind == "recursive":
        lines.append("x-loop: &loop [1, *loop]\n")
    elif kind == "undefined alias":
        lines.insert(i, "x-alias: *nowhere\n")
    elif kind == "deep text":
        n = rng.choice([60, 70, 1000, 20000])
        lines.append("x-deep: " + "[" * n + "]" * n + "\n")
    else:
        lines.append("a1: &same 1\na2: &same 2\nx-same: *same\n")
    return "".join(lines).encode(), kind


class _Hang(Exception):
    pass


def _on_alarm(signum, frame):
    raise _Hang(f"validate took over {HANG_S} s")


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    """The mutated files, written beside a link to fmus/ (the FMU scenario's paths work)."""
    base = tmp_path_factory.mktemp("fuzz")
    (base / "scenarios").mkdir()
    (base / "fmus").symlink_to(ROOT / "fmus")
    rng = random.Random(SEED)
    originals = [(p, p.read_text(), yaml.load(p.read_text(), Loader=LOADER)) for p in SHIPPED]
    files = []
    for n in range(N_FILES):
        src, text, data = originals[n % len(originals)]
        if rng.random() < 0.55:
            mutated, how = mutate_data(rng, data)
            if rng.random() < 0.3:      # two at once
                mutated, how2 = mutate_data(rng, mutated)
                how = f"{how}; {how2}"
            raw = yaml.dump(mutated, Dumper=DUMPER, sort_keys=False, allow_unicode=True).encode()
        else:
            raw, how = mutate_text(rng, text)
        path = base / "scenarios" / f"m{n:04d}_{src.stem}.yaml"
        path.write_bytes(raw)
        files.append((path, how))
    yield files
    shutil.rmtree(base, ignore_errors=True)


def test_mutated_scenarios_validate_or_give_a_located_error(corpus):
    assert len(SHIPPED) >= 5
    problems, outcomes = [], {"ok": 0, "refused": 0}
    old = signal.signal(signal.SIGALRM, _on_alarm)
    try:
        for path, how in corpus:
            signal.setitimer(signal.ITIMER_REAL, HANG_S)
            try:
                validate(path)
                outcomes["ok"] += 1
            except UserError as e:
                outcomes["refused"] += 1
                if not str(e).startswith(f"{path}:"):
                    problems.append(f"{path.name} ({how}): error not located: {e}")
            except BaseException as e:  # noqa: BLE001 - exit 70 or a hang: collect
                problems.append(f"{path.name} ({how}): {type(e).__name__}: {e}\n"
                                + "".join(traceback.format_tb(e.__traceback__)[-3:]))
            finally:
                signal.setitimer(signal.ITIMER_REAL, 0)
    finally:
        signal.signal(signal.SIGALRM, old)
    assert not problems, f"{len(problems)} of {len(corpus)}:\n" + "\n".join(problems[:10])
    # the generator is not trivially refused by the YAML layer: many get to the build
    assert outcomes["ok"] > 0.05 * len(corpus) and outcomes["refused"] > 0.5 * len(corpus), outcomes


def test_a_sample_of_mutated_scenarios_never_runs_into_an_internal_error(corpus, tmp_path,
                                                                         capsys):
    rng = random.Random(SEED + 1)
    valid, refused = [], []
    for item in rng.sample(corpus, 10 * N_RUNS):
        try:
            validate(item[0])
            valid.append(item)
        except UserError:
            refused.append(item)
    sample = valid[:N_RUNS * 3 // 4] + refused[:N_RUNS // 4]    # mostly files that run
    codes = {}
    for path, how in sample:
        validated = (path, how) in valid
        until = 0.02
        try:
            sc, _ = load(path)
            until = min(0.02, sc.start + 20 * sc.base_step)    # a few steps only
            if sc.real_time or sc.realtime:   # paced runs are the real-time tests' business
                data = yaml.load(path.read_text(), Loader=LOADER)
                data["real_time"] = False
                data.pop("realtime", None)
                path.write_text(yaml.dump(data, Dumper=DUMPER, sort_keys=False))
        except UserError:
            pass
        rc = main(["run", str(path), "-o", str(tmp_path / path.stem), "--until", repr(until),
                   "--no-plot"])
        err = capsys.readouterr().err
        assert rc != 70 and "internal error" not in err, f"{path.name} ({how}): {err}"
        assert not (validated and rc == 2), f"validated, then refused: {path.name} ({how}): {err}"
        codes[rc] = codes.get(rc, 0) + 1
    # 5: a mutated value tripped one of the scenario's safety limits (a safe stop)
    assert set(codes) <= {0, 1, 2, 3, 5}, codes
    assert codes.get(0, 0) >= N_RUNS // 2, codes      # most of the sample really ran
