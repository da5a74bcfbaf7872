"""`gac-report`: a sweep's run directories read into tables, a JSON twin and PNG curves.

runs.py       reading a sweep: run directories, their status, the `Summary` of cells
tables.py     the Markdown and JSON report and `write_report` (the report's format)
aggregate.py  IQM intervals, expert-normalised aggregates and profiles, P(X > Y)
stats.py      the estimators (after rliable: IQM, stratified bootstrap, probability of
              improvement)
estimates.py  standard errors against the truth and the seeds (theta.json)
plots.py      curves, profiles, demonstration returns, diagnostics
include.py    cells of earlier reports (`include=<report.json>`)
"""

from gac.report.tables import write_report

__all__ = ["write_report"]
