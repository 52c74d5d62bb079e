"""Studies at scale: study files (TOML), resumable sweeps into SQLite, the Dask backend, results.

The modules, in the order of the data flow: ``spec`` (the descriptions: study, cells, chunks, plan),
``fields`` / ``sizes`` / ``parse`` (reading and validating a study file), ``compute`` (one chunk's rows),
``lock`` and ``store`` (the SQLite database and its single writer), ``dask_backend``, ``runner``
(:func:`run_sweep`) and ``results`` (summary, exports, plots). Each imports only the ones before it.
"""

from repik.studies.compute import RESULT_COLUMNS
from repik.studies.parse import load_study, parse_study
from repik.studies.results import export_results, plot_results, read_rows, read_summary
from repik.studies.runner import SweepInterrupted, SweepReport, run_sweep
from repik.studies.spec import Study

# what a user of studies needs; the chunks, the plan and the database stay in their modules
__all__ = [
    "RESULT_COLUMNS",
    "Study",
    "SweepInterrupted",
    "SweepReport",
    "export_results",
    "load_study",
    "parse_study",
    "plot_results",
    "read_rows",
    "read_summary",
    "run_sweep",
]
