"""The one formatter of a metric summary, for every command that prints one.

A summary is a mapping with ``mean`` and the 95% t interval ``ci_low`` and
``ci_high`` (as ``metrics.json`` writes it); the short keys ``low`` and
``high`` of older sweep summaries are read too. The report's detail adds the
bootstrap interval (``boot_low``, ``boot_high``) and the interquartile mean
(``iqm``).

Examples
--------
>>> s = {"mean": 2.0, "ci_low": 1.5, "ci_high": 2.5, "boot_low": 1.6, "boot_high": 2.4, "iqm": 2.1}
>>> metric_text(s)
'2.0 [1.5, 2.5]'
>>> metric_text(s, form="pm")
'2.0±0.5'
>>> metric_text(s, 2, form="detail")
'2.00 [1.50, 2.50] (boot [1.60, 2.40], IQM 2.10)'
>>> metric_text({"mean": 0.5, "low": 0.25, "high": 0.75}, 2)
'0.50 [0.25, 0.75]'
>>> metric_text({"mean": 3.0, "ci_low": float("nan"), "ci_high": float("nan")})
'3.0 (one run: no interval)'
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Literal

__all__ = ["metric_text", "interval_bounds", "INTERVAL"]

#: How the intervals are computed, for the notes under the tables.
INTERVAL = "95% t interval over runs"


def interval_bounds(summary: Mapping[str, float]) -> tuple[float, float]:
    """The 95% t interval of a summary: ``ci_low``/``ci_high``, else ``low``/``high``."""
    if "ci_low" in summary:
        return summary["ci_low"], summary["ci_high"]
    return summary["low"], summary["high"]


def metric_text(summary: Mapping[str, float], digits: int = 1,
                form: Literal["interval", "pm", "detail"] = "interval") -> str:
    """A summary as text: ``mean [low, high]``, ``mean±half-width``, or the interval with
    the bootstrap interval and the IQM (``detail``)."""
    low, high = interval_bounds(summary)
    mean = summary["mean"]
    if math.isnan(low) or math.isnan(high):  # fewer than two runs: a t interval has no width to show
        return f"{mean:.{digits}f} (one run: no interval)"
    if form == "pm":
        return f"{mean:.{digits}f}±{(high - low) / 2:.{digits}f}"
    text = f"{mean:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"
    if form == "detail":
        text += (f" (boot [{summary['boot_low']:.{digits}f}, {summary['boot_high']:.{digits}f}], "
                 f"IQM {summary['iqm']:.{digits}f})")
    return text
