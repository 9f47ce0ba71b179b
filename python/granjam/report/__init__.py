"""The report of a study (``granjam report``): Table 1 side by side with the paper and a
verdict per table (:mod:`~granjam.report.verdict`), the tables
(:mod:`~granjam.report.tables`), the figures (:mod:`~granjam.report.figures`), the
provenance (:mod:`~granjam.report.provenance`), written as ``report.md`` and a
self-contained ``report.html`` (:mod:`~granjam.report.document`). The entry point is
:func:`granjam.reproduce.report`."""

from .tables import equilibration_drift, phi_table, report_block, side_by_side, study_tables
from .verdict import KNOWN_GAPS, ORDERED_PHI, Gap, Status, agrees, compare_table1, status, verdict_lines

__all__ = [
    "KNOWN_GAPS",
    "ORDERED_PHI",
    "Gap",
    "Status",
    "agrees",
    "compare_table1",
    "equilibration_drift",
    "phi_table",
    "report_block",
    "side_by_side",
    "status",
    "study_tables",
    "verdict_lines",
]
