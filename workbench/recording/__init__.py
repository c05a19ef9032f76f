"""Rerun recordings of workbench sessions: record, view, replay (docs/recording.md).

``SessionRecorder`` (``workbench.recording.recorder``) turns a session's telemetry and
command log into one Rerun recording (a file, a viewer, or both). ``replay`` reads a
recording back into a table, ``view`` opens or renders one. Nothing here imports rerun or
pandas at module level: they are loaded by the functions that need them.

World entities are in cm (the user-facing unit), wheel speeds in mm/s, headings in degrees.
"""

from __future__ import annotations

APPLICATION_ID = "workbench"
DEFAULT_CONNECT_URL = "rerun+http://127.0.0.1:9876/proxy"

__all__ = ["APPLICATION_ID", "DEFAULT_CONNECT_URL"]
