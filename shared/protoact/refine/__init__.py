"""RefineChecker: reviewer notes become verified edits of the intermediate representation.

`refine_notes(y0, notes, protocol)` -> (Y1, one `NoteAccount` per note, warnings). A note is read
into clauses (`reader.py`), each a check over the parse's actions with the edits that would make it
hold (`checks.py`, `edits.py`); the engine (`engine.py`) reports an outcome only when the parse
shows it. `compose.py` is the one module that talks to the rules parser's code.
"""

from protoact.refine.engine import refine_notes

__all__ = ["refine_notes"]
