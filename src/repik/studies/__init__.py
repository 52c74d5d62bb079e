"""Studies at scale: study files (TOML), resumable sweeps into SQLite, the Dask backend, results."""

from repik.studies.spec import Study, load_study, parse_study
from repik.studies.sweep import SweepReport, read_summary, run_sweep

__all__ = ["Study", "SweepReport", "load_study", "parse_study", "read_summary", "run_sweep"]
