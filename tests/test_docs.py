"""The docs are for readers: no sentence of README.md or docs/ runs past 40 words.

Prose only: code blocks, indented commands, tables, headings and HTML comments are not
sentences. An inline code span or a link counts as one word, as a reader takes it in."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).parent.parent
DOCUMENTS = ["README.md", *sorted(str(p.relative_to(ROOT)) for p in (ROOT / "docs").glob("*.md"))]
MOST_WORDS = 40

CODE_SPAN = re.compile(r"`[^`]*`")
LINK = re.compile(r"\[([^\]]*)\]\([^)]*\)")
ABBREVIATION = re.compile(r"\b(e\.g|i\.e|vs|etc|cf|al|eq|Fig|No)\.", re.IGNORECASE)
SENTENCE_END = re.compile(r"(?<=[.!?])\s+(?=[A-Z(*\"'`\[0-9])")
LIST_ITEM = re.compile(r"^([-*+]|\d+\.)\s+")


def _is_not_prose(line: str, in_paragraph: bool) -> bool:
    stripped = line.strip()
    indented_code = line.startswith("    ") and not in_paragraph
    return indented_code or stripped.startswith(("|", "<!--", "#", "!["))


def paragraphs(text: str) -> list[str]:
    """The prose paragraphs and list items of a markdown text, each on one line."""
    found, lines, in_fence = [], [], False

    def close():
        if lines:
            found.append(" ".join(lines))
            lines.clear()

    for line in text.splitlines():
        stripped = line.strip()
        if stripped.startswith("```"):
            close()
            in_fence = not in_fence
        elif in_fence or not stripped or _is_not_prose(line, bool(lines)):
            close()
        else:
            if LIST_ITEM.match(stripped):
                close()
            lines.append(stripped)
    close()
    return found


def sentences(paragraph: str) -> list[str]:
    """A paragraph's sentences, its code spans and links one word each."""
    text = LINK.sub(r"\1", CODE_SPAN.sub("Code", paragraph))  # a capital: it may start one
    text = ABBREVIATION.sub(lambda match: match.group(1), text)
    return SENTENCE_END.split(LIST_ITEM.sub("", text))


def long_sentences(text: str) -> list[str]:
    return [s for p in paragraphs(text) for s in sentences(p) if len(s.split()) > MOST_WORDS]


def test_the_check_reads_prose_and_skips_code_and_tables():
    text = "\n".join(
        [
            "One short sentence. Then " + "word " * 40,
            "",
            "    " + "code " * 50,
            "| " + "cell " * 50 + "|",
            "- an item `with a very long code span " + "x " * 50 + "` ends here.",
            "",
            "From 4.5 to 5.5. " + "Then " * 30 + "`code` starts one. " + "Then " * 30,
        ]
    )
    assert [len(s.split()) for s in long_sentences(text)] == [41]


@pytest.mark.parametrize("document", DOCUMENTS)
def test_no_sentence_runs_past_40_words(document):
    too_long = long_sentences((ROOT / document).read_text())
    assert not too_long, (
        f"{document}: {len(too_long)} sentences over 40 words, the first: " + (too_long[0][:200])
    )
