"""Qualitative facts as a Prolog file that ``swipl`` consults: the text every front end writes.

The command line (``qsn3d facts``, ``narrate``, ``describe``) and the HTTP service
(``GET /scenes/{id}/facts``) write the same text, so it is stated here once.
"""

from __future__ import annotations

# The paper prints facts object by object, so a predicate's clauses are not together.
PROLOG_HEADER = (
    ":- discontiguous is_categorized/2, location_wrt_observer/2, distance_wrt_observer/2,\n"
    "                 close_object/2, is_oriented/3, location_wrt_close_object/3.\n"
)


def prolog_text(comment: str, clauses: list[str]) -> str:
    """Facts as a Prolog file that ``swipl`` consults: a comment line, the header, a clause a line."""
    return f"% {comment}\n" + PROLOG_HEADER + "".join(clause + "\n" for clause in clauses)
