"""The shortest closed loop (the yardstick): direct transcription over the self-motion manifolds."""

from repik.optimal.results import OptimalResult, StartRecord
from repik.optimal.solver import optimal_loop
from repik.optimal.starts import DEFAULT_SEARCH_ENTRIES, close_up, start_entries

__all__ = ["DEFAULT_SEARCH_ENTRIES", "OptimalResult", "StartRecord", "close_up", "optimal_loop", "start_entries"]
