"""A DataFrame as a Markdown table, without pandas' optional ``tabulate`` dependency
(shared by the study scripts, which run from this folder)."""

from __future__ import annotations

import pandas as pd


def markdown(frame: pd.DataFrame, index: bool = True, floatfmt: str = "") -> str:
    table = frame.reset_index() if index else frame
    cols = [" / ".join(map(str, c)) if isinstance(c, tuple) else str(c) for c in table.columns]

    def cell(v) -> str:
        if isinstance(v, float) and floatfmt:
            return format(v, floatfmt)
        return "–" if v is None or (isinstance(v, float) and pd.isna(v)) else str(v)

    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in table.itertuples(index=False)]
    return "\n".join(lines)
