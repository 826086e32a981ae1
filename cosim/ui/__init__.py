"""The operator's page in the browser (``cosim ui``, ``cosim run --ui``), on Bokeh.

* :mod:`~cosim.ui.feed` - a run's telemetry and events from Zenoh, merged into rows
* :mod:`~cosim.ui.layout` - the page's Bokeh models: panels, state, health, faults,
  e-stop (live) or time slider (replay)
* :mod:`~cosim.ui.server` - the Bokeh server on its own thread, loopback / token access
* :mod:`~cosim.ui.live` - feed + page + e-stop of a running run; the ``--ui`` observer
* :mod:`~cosim.ui.replay` - a finished run's recording, panels, faults and summary
* :mod:`~cosim.ui.cli` - ``cosim ui``

Bokeh is the optional extra ``ui`` (``pip install -e ".[ui]"``).
"""
