"""Shared test set-up: no analytics from rerun, the repository root on sys.path."""

from __future__ import annotations

import os

os.environ.setdefault("RERUN_ANALYTICS", "false")
