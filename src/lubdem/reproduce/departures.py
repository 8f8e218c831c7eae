"""Where lubdem departs from the paper's text: one table, written into docs/theory.md and the
reproduction report (``index.html``). Each row: what, the paper's choice, lubdem's default,
and the switch that restores the paper's (markdown: backticks for config names)."""

from __future__ import annotations

import html
import re

HEADER = ("what", "the paper", "lubdem's default", "the paper's choice in lubdem")

DEPARTURES = (
    ('radius a in the film force 6 pi mu a^2 v / h',
     '"a is the sphere radius" (Sec. 2, with Eq. 8): for two equal spheres a = r',
     'the reduced radius R* (r/2 for equal spheres: a quarter of the literal force; Davis '
      'et al. 1986), R* = r at a wall either way',
     '`model = "lubrication_pfc2d"` with `pair_radius = "sphere"`'),
    ('cut-off of the film',
     'none in Eq. 20',
     '`lubrication_paper`: no film below h_c = 1e-3 R*; `lubrication_rough`: coefficient '
      'frozen below h_min = 1e-3 R*',
     '`lubrication_pfc2d` (no cut-off)'),
    ('time integration of the film',
     "PFC2D's explicit step: Eq. 20 from the gap and the half-step velocity",
     "the film's exact impulse, implicit in its own effect on the drift (stable at any dt)",
     '`lubrication_pfc2d`, with `run.dt` given'),
    ('film while the gap opens',
     'not stated (Eq. 20 takes the "approaching velocity")',
     'on approach and separation',
     '`lubrication_pfc2d` with `film = "approach"`'),
    ('friction on wet contact',
     '"a lower friction to account for lubrication" (value not given)',
     'the sediment matrix keeps 0.4, the dry value',
     '`contact.wet_friction`'),
    ('film model of the sediment matrix',
     'Eq. 20',
     '`lubrication_rough`',
     '`contact.model = "lubrication_pfc2d"` (or `"lubrication_paper"`)'),
    ('time step',
     "PFC2D's (not given)",
     't_c / `steps_per_collision`',
     '`run.dt`'),
)


def markdown() -> str:
    """The table as markdown (docs/theory.md holds this text)."""
    lines = ["| " + " | ".join(HEADER) + " |", "| " + " | ".join(["---"] * len(HEADER)) + " |"]
    lines += ["| " + " | ".join(row) + " |" for row in DEPARTURES]
    return "\n".join(lines)


def _cell(text: str) -> str:
    return re.sub(r"`([^`]*)`", r"<code>\1</code>", html.escape(text, quote=False))


def html_table() -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in HEADER)
    body = "".join("<tr>" + "".join(f"<td>{_cell(c)}</td>" for c in row) + "</tr>"
                   for row in DEPARTURES)
    return f"<table><tr>{head}</tr>{body}</table>"
