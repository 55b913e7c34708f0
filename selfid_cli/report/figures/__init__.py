"""The paper's figures, one module each. Each figure function takes the runs and the output
folder, writes its PNG and PDF files (none when the runs do not span what it compares) and
returns what it wrote (``paths``) beside the numbers it drew, so that tests can hold the drawing
to the tables. ``report`` draws every figure in FIGURES, in order."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Protocol

from selfid_cli.report.figures.disturbance import fig_disturbance
from selfid_cli.report.figures.initial_actions import fig_initial
from selfid_cli.report.figures.overlays import fig_overlays
from selfid_cli.report.figures.sigma import fig_sigma
from selfid_cli.report.figures.transfer import fig_transfer
from selfid_cli.report.figures.variants import fig_variants
from selfid_cli.report.runs import Run


class Drawn(Protocol):
    paths: list[Path]


FIGURES: list[Callable[[list[Run], Path], Drawn]] = [fig_overlays, fig_initial, fig_sigma, fig_transfer,
                                                              fig_disturbance, fig_variants]
