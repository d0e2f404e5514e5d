"""The README's controller table, generated from the held-out evaluation pages (never retyped).

    .venv/bin/python docs/results/readme_table.py          # print the table
    .venv/bin/python docs/results/readme_table.py --write  # and put it into README.md

Each row is one controller's paired comparison against passive as ``washsim3d report``
wrote it into ``docs/results/<page>/index.md`` (``PAGES``): the walk p90, amplitude p90,
strikes per case and spin F_ver p90 differences with their verdicts, and the fraction of
cases it walks less in. The active laws come first, then the MR laws, each ordered by its
walk p90 difference. ``tests/docs/test_readme.py`` checks the README holds this very table.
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
    "acceleration_feedback_designed": "acceleration feedback, designed",
    "acceleration_feedback_scheduled": "acceleration feedback, scheduled",
    "repetitive_scheduled": "repetitive, scheduled",
    "mr_constant_0v": "MR 0 V (no current)",
    "groundhook": "MR groundhook",
    "mr_schedule_designed": "MR schedule, designed",
    "sky_ground_hybrid_designed": "MR sky-ground hybrid, designed",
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


def readme_table(readme: str) -> str:
    """The table as the README holds it: from its header line to the next blank line."""
    start = readme.index(HEADER.splitlines()[0])
    end = readme.index("\n\n", start)
    return readme[start:end]


def main() -> None:
    generated = table()
    print(generated)
    if "--write" in sys.argv[1:]:
        path = ROOT / "README.md"
        text = path.read_text()
        path.write_text(text.replace(readme_table(text), generated))


if __name__ == "__main__":
    main()
