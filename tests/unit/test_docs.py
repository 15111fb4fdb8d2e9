"""The documentation's generated parameter section matches the shipped parameter files."""

from pathlib import Path

from footwell.model.summary import model_markdown

DOC = Path(__file__).resolve().parents[2] / "docs" / "model.md"


def test_generated_parameter_section_is_current(model):
    text = DOC.read_text(encoding="utf-8")
    start = text.index("<!-- BEGIN GENERATED PARAMETERS -->") + len("<!-- BEGIN GENERATED PARAMETERS -->")
    end = text.index("<!-- END GENERATED PARAMETERS -->")
    assert text[start:end].strip() == model_markdown(model).strip(), "run: footwell model --markdown, and paste it into docs/model.md"


def test_every_assumption_is_in_the_docs(model):
    text = DOC.read_text(encoding="utf-8")
    for kind, table, reason in model.assumptions():
        assert reason.replace("|", "/") in text, (kind, table)
