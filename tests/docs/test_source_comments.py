"""No measured result stays in a comment or docstring of src/: a comment says why, and the
number lives on the status page (docs/status.md) or in docs/notebook/."""

import io
import re
import tokenize
from pathlib import Path

SRC = Path(__file__).resolve().parents[2] / "src" / "hfvlab"

NUMBER_UNIT = r"\d+(?:\.\d+)?\s?(?:s|ms|ft|ft/s|deg|deg/s|%|rad/s|1/s)(?![\w/])"
#: a count of runs ("32 of 200"), or a number with a unit in a phrase that reports an
#: outcome or a cost: what a run or a benchmark gave, not what the paper or a default sets
MEASURED = [
    re.compile(r"\b\d+ of \d+\b"),
    re.compile(rf"\b(?:measured|took|costs?|ended|leaves|lasted)\b[^.;]*{NUMBER_UNIT}", re.I),
    re.compile(
        rf"{NUMBER_UNIT}[^.;]*\b(?:against|instead of|faster|slower|before)\b[^.;]*"
        rf"\d",
        re.I,
    ),
    re.compile(r"\b\d+(?:\.\d+)? times (?:faster|slower)\b", re.I),
    re.compile(r"\b\d+\.\d+ against \d+(?:\.\d+)?"),
    re.compile(rf"{NUMBER_UNIT} (?:a|per|each) (?:run|call|step|batch)\b"),
]


def measured_results(text: str) -> list[tuple[int, str]]:
    """(line, text) of each comment or docstring line of Python ``text`` that carries a
    measured result."""
    out = []
    for tok in tokenize.generate_tokens(io.StringIO(text).readline):
        is_doc = tok.type == tokenize.STRING and tok.string.lstrip("rbuRBU").startswith(
            ('"""', "'''")
        )
        if tok.type != tokenize.COMMENT and not is_doc:
            continue
        for k, line in enumerate(tok.string.splitlines()):
            if any(p.search(line) for p in MEASURED):
                out.append((tok.start[0] + k, line.strip()))
    return out


def test_the_detector_finds_measured_results_and_spares_specifications():
    hits = measured_results(
        "# the full scenario leaves the Q envelope at 17.3 s\n"
        "# 32 of 200 draws keep every envelope\n"
        "x = 1  # pinned: 1.73 against 1.20 s per run\n"
        '"""Unpinned, two workers ran 1.4 times slower."""\n'
        "# op by op the two jacfwd cost a lot, 0.7 s per call\n"
    )
    assert [n for n, _ in hits] == [1, 2, 3, 4, 5]
    assert (
        measured_results(
            "# sin(pi t / 10) on h_dot for t > 200 s (§5)\n"
            "# the elevator limit, 20 deg (§5); dt = 1 ms by default\n"
            "# a holdable end: a climb-rate error within ~0.5 ft/s\n"
            'y = "17.3 s"  # a string, not a comment\n'
        )
        == []
    )


def test_no_source_comment_carries_a_measured_result():
    found = [
        f"{p.relative_to(SRC.parent)}:{n}: {line}"
        for p in sorted(SRC.rglob("*.py"))
        for n, line in measured_results(p.read_text())
    ]
    assert not found, "measured results in src/ comments (move them to docs):\n" + "\n".join(found)
