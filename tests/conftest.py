"""Repo-level tests import their shared helpers (graph_helpers) from this folder."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
