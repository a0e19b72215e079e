"""docs/precision.md's hand-written blocks: the generator carries what stands between
``<!-- kept: NAME -->`` markers over from the document it replaces, verbatim, and only
the names it knows."""

from __future__ import annotations

from pneumatic_fmu.studies import precision


def test_kept_blocks_come_back_verbatim_and_unknown_ones_are_dropped():
    body = "line one with | a table | cell |\n\n- a bullet, 0.079 s"
    text = "\n".join(["# doc", *precision._kept("model-error-notes", {"model-error-notes": body}), "",
                      "<!-- kept: not-a-block -->", "old", "<!-- /kept: not-a-block -->", ""])
    blocks = precision.kept_blocks(text)
    assert blocks == {"model-error-notes": body}
    # written again from what was read: the same lines
    assert "\n".join(precision._kept("model-error-notes", blocks)) in text


def test_a_missing_block_says_it_was_not_measured():
    lines = precision._kept("cost-callgrind", {})
    assert lines[0] == "<!-- kept: cost-callgrind -->" and lines[-1] == "<!-- /kept: cost-callgrind -->"
    assert "Not measured yet" in lines[1] and "callgrind" in lines[1]


def test_the_committed_document_has_every_kept_block():
    text = (precision.paths.DOCS / "precision.md").read_text()
    blocks = precision.kept_blocks(text)
    assert set(blocks) == set(precision.KEPT)
    assert not any("Not measured yet" in b for b in blocks.values())
