"""Regenerate the schema-derived documents: configs/default.yaml and the README's config table.

Run by `make docs`; tests/test_config.py fails when either is stale.
"""

from pathlib import Path

from wallimpact.config import defaults_yaml, reference_markdown

ROOT = Path(__file__).resolve().parent.parent
START, END = "<!-- config-reference:start -->\n", "<!-- config-reference:end -->"


def main():
    (ROOT / "configs" / "default.yaml").write_text(defaults_yaml())
    readme = ROOT / "README.md"
    text = readme.read_text()
    head, rest = text.split(START, 1)
    _, tail = rest.split(END, 1)
    readme.write_text(head + START + reference_markdown() + END + tail)


if __name__ == "__main__":
    main()
