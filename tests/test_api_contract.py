"""The OpenAPI document is the contract: schemathesis (property-based, driven by the document) runs
every operation against a real `qsn3d serve` (uvicorn, loopback) and checks each answer against what
the document says: status codes, content types, response schemas, that schema-valid requests are
accepted and schema-invalid ones refused, and that a 405 names the path's methods (``Allow``).

Bounded and deterministic: a few examples per operation (derandomized), in well under a minute.
The cases are drawn from the document of an in-process ``create_app`` (schemathesis parametrizes at
collection time) and sent over HTTP to the served one, which must be the same document.
Some rules are beyond JSON Schema and stated in the document's descriptions: object ids unique
within a scene, and parameter overrides that agree with each other (numbers increasing, labels
matching bounds, the front angle below the back angle; kb/params.pl checks them): cases that could
break them are not sent. And whether a question is English the grammar parses or a goal Prolog the
sandbox runs (``/ask`` may refuse a schema-valid one with 422). Point-cloud bodies are not generated.
"""

from __future__ import annotations

import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
import schemathesis
from qsn3d.server.app import create_app
from schemathesis.checks import positive_data_acceptance
from schemathesis.config import SchemathesisConfig

from tests.support import Server

SCENE = Path(__file__).resolve().parent.parent / "scenes" / "living-room.json"
MAX_EXAMPLES = 12


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    running = Server(tmp_path_factory.mktemp("contract") / "data", "--max-body", "1000000")
    yield running
    running.stop()


def _within_the_document(body: Any) -> bool:
    """Whether a scene body follows the two rules the document can only say in words."""
    if not isinstance(body, dict) or not isinstance(body.get("objects"), list):
        return True
    ids = [obj.get("id") for obj in body["objects"] if isinstance(obj, dict)]
    params = body.get("params")
    return len(ids) == len(set(map(str, ids))) and not (isinstance(params, dict) and params)


@schemathesis.hook
def filter_case(context: Any, case: Any) -> bool:
    if case.path != "/scenes" or case.method.upper() != "POST":
        return True
    # A point cloud is any bytes to the document (format: binary); whether a capture can be perceived
    # is for perception to say, and takes a while: tests/test_service.py sends real clouds.
    return case.media_type == "application/json" and _within_the_document(case.body)


_STORE = tempfile.TemporaryDirectory(prefix="qsn3d-contract-")
DOCUMENT = create_app(Path(_STORE.name) / "data").openapi()
CONFIG = SchemathesisConfig.from_dict({"seed": 20261218,
                                       "generation": {"max-examples": MAX_EXAMPLES, "deterministic": True}})
schema = schemathesis.openapi.from_dict(DOCUMENT, config=CONFIG)


def test_the_served_document_is_the_one_tested(server: Server) -> None:
    assert httpx.get(server.url + "/openapi.json", timeout=30).json() == DOCUMENT


@schema.parametrize()
def test_the_service_keeps_its_openapi_contract(case: Any, server: Server) -> None:
    # Whether a string is a question the grammar parses, or a goal the sandbox runs, is beyond JSON
    # Schema: the document says 422 with a reason, and tests/test_service.py checks the answers.
    excluded = [positive_data_acceptance] if case.path == "/ask" else []
    case.call_and_validate(base_url=server.url, timeout=30, excluded_checks=excluded)
