"""The docs show the shipped runs' figures: the tables of docs/reproduction.md and the README's
activations against docs/figures/reproduction/summary.json (the output of `footwell reproduce
--route both --sweep --out docs/figures/reproduction`), and the tables of the options' pages
against the tables their examples wrote beside their figures (docs/figures/*/*.md). Until
session 20 these were synced by hand and nothing checked them (only the restraints example's
CSV); a re-run that moved a figure and a doc left behind would now fail here."""

import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SUMMARY = json.loads((ROOT / "docs/figures/reproduction/summary.json").read_text())
REPORT = (ROOT / "docs/reproduction.md").read_text(encoding="utf-8")
README = (ROOT / "README.md").read_text(encoding="utf-8")

#: the peak table's row labels: (crash, series)
PEAK_ROWS = {
    "NM F_RF rearfoot": ("NM", "F_RF"), "MN F_RF rearfoot": ("MN", "F_RF"), "MX F_RF rearfoot": ("MX", "F_RF"),
    "MN F_AT Achilles": ("MN", "F_AT"), "MX F_AT Achilles": ("MX", "F_AT"),
    "NM F_AJ ankle (hinge force)": ("NM", "F_AJ"), "MN F_AJ ankle (hinge force)": ("MN", "F_AJ"),
    "MX F_AJ ankle (hinge force)": ("MX", "F_AJ"),
    "MN F_AJC bone-on-bone": ("MN", "F_AJC"), "MX F_AJC bone-on-bone": ("MX", "F_AJC"),
}


def table_rows(text: str, first_cell: str, prefix: bool = False) -> list[list[str]]:
    """The cells of every markdown table row whose first cell is ``first_cell`` (or, with
    ``prefix``, starts with it and a space)."""
    rows = []
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("|") and (cells[0] == first_cell or (prefix and cells[0].startswith(first_cell + " "))):
            rows.append(cells)
    return rows


@pytest.mark.parametrize("label", PEAK_ROWS)
def test_the_peak_table_is_the_shipped_run(label):
    crash, series = PEAK_ROWS[label]
    rows = table_rows(REPORT, label)
    assert len(rows) == 1, f"docs/reproduction.md has {len(rows)} rows {label!r}"
    ours, paper, ratio = rows[0][1], rows[0][2], rows[0][3]
    peak = SUMMARY["scenarios"][crash][f"peak_{series}_N"]
    paper_series = "F_AJ" if series == "F_AJC" else series  # the paper has no bone-on-bone force
    paper_peak = SUMMARY["paper"]["scenarios"][crash][f"peak_{paper_series}_N"]
    assert int(ours) == round(peak), f"{label}: the report says {ours} N, the shipped run {peak:.1f} N"
    assert float(paper.split()[0]) == paper_peak
    assert float(ratio) == pytest.approx(round(peak / paper_peak, 2), abs=1e-9)


@pytest.mark.parametrize("muscle", ["glutei", "hamstrings", "rectus_femoris", "vasti", "gastrocnemius", "soleus"])
def test_the_activation_table_is_the_shipped_optimum(muscle):
    rows = table_rows(REPORT, muscle.replace("_", " "))
    assert rows, f"docs/reproduction.md has no activation row for {muscle}"
    shown = float(rows[0][1].strip("*").rstrip(" %").strip("*"))
    assert shown == round(100 * SUMMARY["braking"]["activations"][muscle], 1)


def test_the_sum_of_activations_and_the_readme_agree_with_the_shipped_optimum():
    act = SUMMARY["braking"]["activations"]
    assert float(table_rows(REPORT, "sum of activations")[0][1]) == round(sum(act.values()), 3)
    m = re.search(r"vasti (\d+\.\d) %,\s+soleus\s+(\d+\.\d) %", README)
    assert m, "the README no longer quotes the optimum's activations in the expected form"
    assert (float(m.group(1)), float(m.group(2))) == (round(100 * act["vasti"], 1), round(100 * act["soleus"], 1))


#: (doc, table its example wrote, the fewest rows they must share): every doc row whose first two
#: cells (in a table of as many columns) match a row of the example's own table must show its values
GENERATED_TABLES = [
    ("docs/intrusion.md", "docs/figures/intrusion/intrusion.md", 30),
    ("docs/intrusion.md", "docs/figures/intrusion/file_vs_ramp.md", 5),
    ("docs/knee_bolster.md", "docs/figures/knee_bolster/knee_bolster_peaks.md", 10),
    ("docs/bracing.md", "docs/figures/bracing/bracing.md", 10),
    ("docs/reproduction.md", "docs/figures/reproduction/sensitivity.md", 15),
    ("docs/restraints.md", "docs/figures/restraints/restraints.md", 30),
]


def keyed_rows(text: str) -> dict:
    """{(number of columns, first cell, second cell): cells} of every table body row."""
    rows, in_table = {}, False
    for line in text.splitlines():
        if not line.startswith("|"):
            in_table = False
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if not in_table:  # the header
            in_table = True
        elif not set(line.replace("|", "").strip()) <= set("-: "):
            rows[(len(cells), cells[0], cells[1] if len(cells) > 1 else "")] = cells
    return rows


def same_cell(a: str, b: str) -> bool:
    if a == b:
        return True
    try:  # "0" in a doc for the example's "0.00", also in lists "0, 0" for "0.00, 0.00"
        xs, ys = a.split(","), b.split(",")
        return len(xs) == len(ys) and all(float(x) == float(y) for x, y in zip(xs, ys))
    except ValueError:
        return False


@pytest.mark.parametrize("doc, generated, fewest", GENERATED_TABLES)
def test_doc_tables_show_what_their_example_wrote(doc, generated, fewest):
    d, g = keyed_rows((ROOT / doc).read_text(encoding="utf-8")), keyed_rows((ROOT / generated).read_text(encoding="utf-8"))
    shared = [k for k in d if k in g]
    assert len(shared) >= fewest, f"{doc} shares only {len(shared)} rows with {generated}"
    for k in shared:
        assert all(same_cell(a, b) for a, b in zip(d[k], g[k], strict=True)), f"{doc}: {' | '.join(d[k])}\n  {generated}: {' | '.join(g[k])}"


UNCERTAINTY = json.loads((ROOT / "docs/figures/uncertainty/uncertainty.json").read_text())


@pytest.mark.parametrize("key", sorted(UNCERTAINTY["peaks"]))
def test_the_uncertainty_table_is_the_shipped_study(key):
    """reproduction.md section 8's table against docs/figures/uncertainty/uncertainty.json (the
    output of `footwell reproduce --uncertainty 1000 --out docs/figures/uncertainty`)."""
    crash, series = key.split("_", 1)
    rows = [r for r in table_rows(REPORT, f"{crash} {series}", prefix=True) if len(r) == 6]
    assert len(rows) == 1, f"reproduction.md has {len(rows)} uncertainty rows for {key}"
    median, band, paper, pct, inside = rows[0][1:]
    q = UNCERTAINTY["peaks"][key]
    assert int(median) == round(q["median"])
    assert band == f"{round(q['p05'])}–{round(q['p95'])}"
    assert float(paper) == q["paper"]
    assert pct == f"{round(q['paper_percentile'])} %"
    assert inside == ("yes" if q["paper_inside_90"] else "no")
