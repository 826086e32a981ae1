"""CLI plugin: ``cosim serve`` and ``cosim monitor``."""

from __future__ import annotations


def register(subparsers) -> None:
    from .server import add_parser as add_serve
    from .telemetry import add_parser as add_monitor
    add_serve(subparsers)
    add_monitor(subparsers)
