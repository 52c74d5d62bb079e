"""The free entry configuration: entries on the self-motion manifold, their acceptability, the entry search."""

from repik.entry.acceptability import check_configurations, check_paths, segment_distances
from repik.entry.manifold import (
    EntrySet,
    dedupe,
    given_entries,
    grid_entries,
    periodic_joints,
    random_entries,
    wrap_entries,
)
from repik.entry.polish import polish_coefficients
from repik.entry.search import SearchResult, search

__all__ = [
    "EntrySet",
    "SearchResult",
    "check_configurations",
    "check_paths",
    "dedupe",
    "given_entries",
    "grid_entries",
    "periodic_joints",
    "polish_coefficients",
    "random_entries",
    "search",
    "segment_distances",
    "wrap_entries",
]
