"""Self-contained HTML reports of stored runs and of the studies."""

from cokitting.report.run import run_report, write_run_report
from cokitting.report.studies import (
    alpha_report,
    experiment_report,
    layout_report,
    worker_report,
)

__all__ = [
    "alpha_report",
    "experiment_report",
    "layout_report",
    "run_report",
    "worker_report",
    "write_run_report",
]
