"""``/ask`` and ``/diff``: questions in English, Prolog goals in the sandbox, and what changed
between two stored scenes (kb/reasoning.py, kb/query.py)."""

from __future__ import annotations

from fastapi import APIRouter, Query
from fastapi.responses import JSONResponse
from qsn3d.kb.reasoning import QuestionError
from qsn3d.server.errors import ERRORS
from qsn3d.server.routes import Service
from qsn3d.server.schemas import Answer, AskNotUnderstood, AskRequest, DiffOut, ErrorBody, QueryAnswer

router = APIRouter(tags=["reasoning"])


@router.post("/ask", response_model=Answer | QueryAnswer, responses=ERRORS | {
    400: {"model": ErrorBody, "description": "the body is not JSON"},
    422: {"model": AskNotUnderstood | ErrorBody,
          "description": "invalid input; a question the grammar cannot read also has `suggestions`"},
    503: {"model": ErrorBody, "description": "too many sandboxed goals at once"}})
def ask(request: AskRequest, service: Service) -> Answer | QueryAnswer | JSONResponse:
    """An English question (answered in English) or a Prolog goal (run in the sandbox) about a scene."""
    try:
        return service.ask(request)
    except QuestionError as error:
        body = AskNotUnderstood(detail=str(error), suggestions=error.suggestions)
        return JSONResponse(body.model_dump(), status_code=422)


@router.get("/diff", response_model=DiffOut, responses=ERRORS)
def diff(service: Service, before: str = Query(..., max_length=40), after: str = Query(..., max_length=40)
         ) -> DiffOut:
    """What changed from scene ``before`` to scene ``after``, the plan to put it back, and its steps in order,
    checked in Prolog."""
    return service.diff(before, after)
