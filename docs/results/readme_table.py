"""The README's result tables, generated from the evaluation pages (never retyped).

    .venv/bin/python docs/results/readme_table.py          # print the tables
    .venv/bin/python docs/results/readme_table.py --write  # and put them into README.md

- The controllers (:func:`table`): each row one controller's paired comparison against
  passive as ``washsim3d report`` wrote it into ``docs/results/<page>/index.md``
  (``PAGES``): the walk p90, amplitude p90, strikes per case and spin F_ver p90
  differences with their verdicts, and the fraction of cases it walks less in. The active
  laws come first, then the MR laws, each ordered by its walk p90 difference.
- The spin supervisors (:func:`supervisor_table`): ``SUPERVISOR_PAGE``'s spin supervision
  and statistics tables, a row per supervisor in the page's order.

``tests/docs/test_readme.py`` checks the README holds these very tables.
"""

from __future__ import annotations

import re
import sys
from decimal import ROUND_HALF_UP, Decimal
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PAGES = ("held_out_n128", "held_out_n128_more")
"""The evaluation pages the table is made from, in docs/results/."""
LABELS = {
    "acceleration_feedback_designed_32": "acceleration feedback, designed on 32 cases",
    "acceleration_feedback_designed": "acceleration feedback, designed (older machine, 8 cases)",
    "acceleration_feedback_scheduled": "acceleration feedback, scheduled",
    "repetitive_scheduled": "repetitive, scheduled",
    "mr_constant_0v": "MR 0 V (no current)",
    "groundhook": "MR groundhook",
    "mr_schedule_designed": "MR schedule, designed (older machine, 8 cases)",
    "mr_schedule_designed_32": "MR schedule, designed on 32 cases",
    "sky_ground_hybrid_designed": "MR sky-ground hybrid, designed (older machine, 8 cases)",
    "sky_ground_hybrid_designed_32": "MR sky-ground hybrid, designed on 32 cases",
    "lyapunov": "MR Lyapunov",
    "bang_bang": "MR bang-bang",
    "skyhook_continuous": "MR skyhook, continuous",
    "skyhook_on_off": "MR skyhook, on-off",
    "mr_constant_2_25v": "MR 2.25 V",
    "clipped_optimal": "MR clipped optimal",
}
"""Each page label (the controller file's name or kind) as the README names it."""
HEADER = (
    "| controller | cases | walk p90 [mm] | amplitude p90 [mm] | strikes per case | spin F_ver p90 [N] "
    "| walks less in |\n| --- | ---: | ---: | ---: | ---: | ---: | ---: |"
)
VERDICTS = {"better": "better", "worse": "worse", "no detectable difference": "no difference"}
_NUMBER = r"([+-]\d+\.\d+)"
_CELL = re.compile(rf"^{_NUMBER} \[{_NUMBER}, {_NUMBER}\] \((better|worse|no detectable difference)\)$")


def paired_rows(page: Path) -> list[dict[str, object]]:
    """The rows of a page's "Paired comparison" table: label, cases and each cell parsed."""
    text = page.read_text()
    section = text[text.index("## Paired comparison") :]
    rows = []
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 8 or not cells[1].isdigit():
            continue
        parsed = []
        for cell in cells[2:7]:
            match = _CELL.match(cell)
            if match is None:
                raise ValueError(f"{page}: cannot read the paired cell {cell!r}")
            parsed.append((*map(float, match.groups()[:3]), match.group(4)))
        walk, _median, amplitude, strikes, force = parsed
        rows.append(
            {"label": cells[0], "cases": int(cells[1]), "walk": walk, "amplitude": amplitude,
             "strikes": strikes, "force": force, "less": cells[7]}
        )  # fmt: skip
    return rows


def _signed(value: float, digits: int) -> str:
    """The page's one-decimal value at ``digits``, halves away from zero (as read: 482.5 N
    shows as 483; the page's own rounding is not known better)."""
    rounded = Decimal(repr(value)).quantize(Decimal(1).scaleb(-digits), rounding=ROUND_HALF_UP)
    text = f"{rounded:+.{digits}f}"
    return text.replace("-", "\u2212")


def _digits(value: float) -> int:
    return 0 if abs(value) >= 100 else 1


def _with_interval(cell: tuple[float, float, float, str], digits: int) -> str:
    value, low, high, verdict = cell
    return f"{_signed(value, digits)} [{_signed(low, digits)}, {_signed(high, digits)}] {VERDICTS[verdict]}"


def _plain(cell: tuple[float, float, float, str]) -> str:
    value, verdict = cell[0], cell[3]
    return f"{_signed(value, _digits(value))} {VERDICTS[verdict]}"


def table(docs: Path = ROOT / "docs" / "results") -> str:
    """The README's controller table (header and rows) from the pages."""
    rows = [row for name in PAGES for row in paired_rows(docs / name / "index.md")]
    unknown = [row["label"] for row in rows if row["label"] not in LABELS]
    if unknown:
        raise ValueError(f"no README name for {unknown}: add them to LABELS")
    rows.sort(key=lambda r: (LABELS[r["label"]].startswith("MR "), r["walk"][0]))
    lines = [HEADER]
    for r in rows:
        walk = r["walk"]
        lines.append(
            f"| {LABELS[r['label']]} | {r['cases']} | {_with_interval(walk, _digits(walk[0]))} "
            f"| {_with_interval(r['amplitude'], 1)} | {_plain(r['strikes'])} | {_plain(r['force'])} "
            f"| {r['less'].rstrip('%')} % |"
        )
    return "\n".join(lines)


SUPERVISOR_PAGE = "held_out_laundry"
SUPERVISOR_LABELS = {
    "supervisor_designed_fixed_1000": "fixed 1000 rpm",
    "supervisor_designed": "cap only (0.30 kg m)",
    "supervisor_designed_redistributing": "redistributing, up to 4 times",
}
SUPERVISOR_HEADER = (
    "| supervisor | spin (of 1000 rpm) | refused | walk < 5 mm | walk max [mm] | strikes "
    "| redistributions, time added per load | m_u spun with, median / p90 [kg m] |\n"
    "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
)


def _section_rows(text: str, heading: str) -> dict[str, list[str]]:
    """The rows of the first table under ``## heading``: label -> its other cells."""
    section = text[text.index(f"## {heading}") :].split("\n## ")[0]
    rows = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("|") and len(cells) > 2 and cells[1].isdigit():
            rows[cells[0]] = cells[1:]
    return rows


def supervisor_table(docs: Path = ROOT / "docs" / "results") -> str:
    """The README's spin-supervisor table from the laundry evaluation's page."""
    text = (docs / SUPERVISOR_PAGE / "index.md").read_text()
    stats, spins = _section_rows(text, "Statistics per controller"), _section_rows(text, "Spin supervision")
    lines = [SUPERVISOR_HEADER]
    for label, spin in spins.items():
        _cases, _mean, share, refused, below, redistributions, added, unbalance = spin
        walk_max, strikes = stats[label][3], stats[label][5]
        extra = "0" if float(redistributions) == 0 else f"{redistributions}, {added} s"
        lines.append(
            f"| {SUPERVISOR_LABELS[label]} | {share.rstrip('%')} % | {refused} | {below.rstrip('%')} % "
            f"| {walk_max} | {strikes} | {extra} | {unbalance} |"
        )
    return "\n".join(lines)


def readme_table(readme: str, header: str = HEADER) -> str:
    """A table as the README holds it: from its header line to the next blank line."""
    start = readme.index(header.splitlines()[0])
    end = readme.index("\n\n", start)
    return readme[start:end]


GENERATED = ((HEADER, table), (SUPERVISOR_HEADER, supervisor_table))
"""Each README table (its header) and the function that makes it."""


def main() -> None:
    path = ROOT / "README.md"
    text = path.read_text()
    for header, make in GENERATED:
        generated = make()
        print(generated, end="\n\n")
        text = text.replace(readme_table(text, header), generated)
    if "--write" in sys.argv[1:]:
        path.write_text(text)


if __name__ == "__main__":
    main()
