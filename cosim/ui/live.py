"""The live page of a run: its telemetry feed, the Bokeh page and the e-stop, served.

:class:`LivePage` is what ``cosim ui RUN --connect EP`` starts; :class:`LiveUi` is the
observer that starts one inside ``cosim run --ui`` when the run begins (it knows the
run id then). The page only reads the run's telemetry and sends its e-stop
(:func:`cosim.bus.estop.send_estop`, the same as ``cosim estop``).
"""

from __future__ import annotations

import sys
from typing import Callable, Sequence

from ..bus.estop import operator, send_estop
from ..errors import UserError
from .feed import TelemetryFeed
from .layout import Panel, live_document, panels_from
from .server import DEFAULT_LISTEN, UiServer, session_authorised


class LivePage:
    """Feed + server for run ``run`` on an open Zenoh ``session`` (not closed here).

    ``panels``: a list, or None for one panel per component seen when a page opens.
    """

    def __init__(self, session, run: str, panels: Sequence[Panel] | None = None,
                 listen: str = DEFAULT_LISTEN, token: str | None = None, title: str = "",
                 probe: str | None = None, where: str = "--listen"):
        self.session, self.run = session, run
        self.feed = TelemetryFeed(session, run)
        chosen: Sequence[Panel] | Callable = (
            panels if panels else (lambda: panels_from(columns=self.feed.columns)))
        self.server = UiServer(None, listen, token, where)
        token = self.server.token
        self.server.make_doc = live_document(
            self.feed, chosen, self.estop,
            authorised=lambda doc: session_authorised(doc, token), title=title, probe=probe)

    @property
    def url(self) -> str:
        return self.server.url

    def estop(self, reason: str = "") -> None:
        send_estop(self.session, self.run, reason, by=f"cosim ui, {operator()}")

    def start(self) -> "LivePage":
        self.feed.start()
        try:
            self.server.start()
        except BaseException:
            self.feed.stop()
            raise
        print(f"cosim ui: run {self.run} on {self.url}", file=sys.stderr, flush=True)
        return self

    def close(self) -> None:
        self.server.stop()
        self.feed.stop()


class LiveUi:
    """Observer for ``cosim run --ui``: the run's live page from its start; call
    :meth:`close` when the run is over (the page shows the end until then)."""

    def __init__(self, session, panels: Sequence[Panel] | None = None,
                 listen: str = DEFAULT_LISTEN, token: str | None = None, title: str = ""):
        self.session, self.panels, self.listen = session, panels, listen
        self.token = UiServer(None, listen, token, "--ui-listen").token  # refused now
        self.title = title
        self.page: LivePage | None = None

    def start(self, execution) -> None:
        for p in self.panels or ():     # the scenario's panels are checked; --ui-signal's now
            for name in [*p.signals, *(p.error or ())]:
                try:
                    execution.system.variable(name)
                except UserError as e:
                    raise UserError(e.message, "--ui-signal") from None
        run = getattr(execution, "run_id", None) or "default"
        self.page = LivePage(self.session, run, self.panels, self.listen, self.token,
                             self.title, where="--ui-listen").start()

    def observe(self, t_ns: int) -> None:
        pass

    def stop(self, result) -> None:
        pass

    def close(self) -> None:
        if self.page is not None:
            self.page.close()
            self.page = None
