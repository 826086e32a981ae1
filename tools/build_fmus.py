#!/usr/bin/env python
"""Build the shipped C FMUs (fmus/<name>/) into fmus/build/*.fmu (FMI 2.0 and 3.0).

Usage: python tools/build_fmus.py [names...] [-o DIR] [--no-fmi3] [--check]
Same as ``cosim fmu build``.
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from cosim.errors import UserError  # noqa: E402
from cosim.fmi.build import main  # noqa: E402

if __name__ == "__main__":
    try:
        sys.exit(main())
    except UserError as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)
