"""The friction-brake study of docs/brake.md (``pneumatic-fmu brake``): which structure of the
plant's brake reproduces section 5.7 (EXP22-EXP24). :mod:`.study` holds the candidates, their
ranges and the statements, :mod:`.report` and :mod:`.text` write the document from the
records, :mod:`.cli` is the command."""
