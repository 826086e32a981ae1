"""Errors a user can act on.

:class:`UserError` is bad input (a scenario, a data file, a command-line
argument): the CLI prints its message, which names the place (file, line, key)
and what was expected, and exits with status 2, never a traceback.
Component failures at run time are :class:`cosim.component.ComponentError`.
"""

from __future__ import annotations


class UserError(Exception):
    """Bad input. ``where`` is a location such as ``'case1.yaml:12: components.ctrl.kp'``."""

    def __init__(self, message: str, where: str | None = None):
        self.message = message
        self.where = where
        super().__init__(f"{where}: {message}" if where else message)
