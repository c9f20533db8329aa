"""Who may call the service (server/auth.py, the Gate of server/middleware.py): tokens from a token
file, read and write roles, over real HTTP through uvicorn, on loopback addresses only."""

from __future__ import annotations

import argparse
import hmac
import json
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from qsn3d.server import auth, serve_cli
from qsn3d.server.auth import TokenFileError, TokenTable

from tests.support import ROOT, Server

SCENE = json.loads((ROOT / "scenes" / "living-room.json").read_text())
READ = "read-token-0123456789abcdef"
WRITE = "write-token-0123456789abcdef"
TOKENS = f"# tokens of the test service\n{READ} read\n\n{WRITE}   write   # the robot\n"


def token_file(directory: Path, text: str = TOKENS, mode: int = 0o600) -> Path:
    path = directory / "tokens"
    path.write_text(text)
    path.chmod(mode)
    return path


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    directory = tmp_path_factory.mktemp("auth")
    running = Server(directory / "data", "--token-file", str(token_file(directory)), "--access-log",
                     host="127.0.0.2")
    yield running
    running.stop()


def bearer(token: str) -> dict[str, str]:
    return {"Authorization": f"Bearer {token}"}


# -- the token file ----------------------------------------------------------------------------

def test_the_file_gives_roles_and_ignores_comments(tmp_path: Path) -> None:
    table = TokenTable.read(token_file(tmp_path))
    assert len(table) == 2
    assert table.caller(f"Bearer {READ}", "1.2.3.4").role == "read"
    assert table.caller(f"bearer {WRITE}", "1.2.3.4").role == "write"
    for header in (None, "", "Bearer", f"Basic {WRITE}", f"Bearer {WRITE}x", f"Bearer {WRITE[:-1]}", "Bearer # the"):
        caller = table.caller(header, "1.2.3.4")
        assert caller.role is None and caller.key == "address:1.2.3.4"
    assert WRITE not in repr(table) and READ not in repr(table)


@pytest.mark.parametrize("mode", [0o640, 0o604, 0o620, 0o644])
def test_a_file_others_may_read_or_write_is_refused(tmp_path: Path, mode: int) -> None:
    with pytest.raises(TokenFileError, match="chmod 600"):
        TokenTable.read(token_file(tmp_path, mode=mode))


@pytest.mark.parametrize("text, reason", [
    ("", "no token"), ("# only a comment\n", "no token"), (f"{WRITE}\n", "line 1"),
    (f"{WRITE} admin\n", "line 1"), (f"{READ} read\n{WRITE} write extra\n", "line 2"),
    ("short read\n", "at least"), (f"{READ} read\n{READ} write\n", "twice")])
def test_a_wrong_file_is_refused_naming_the_line_not_the_token(tmp_path: Path, text: str, reason: str) -> None:
    with pytest.raises(TokenFileError, match=reason) as error:
        TokenTable.read(token_file(tmp_path, text))
    assert READ not in str(error.value) and WRITE not in str(error.value)


def test_every_token_is_compared_in_constant_time(monkeypatch: pytest.MonkeyPatch) -> None:
    """Whatever is presented, right or wrong, first or last token, the lookup compares one digest
    of the same length with every known token: no early exit, nothing that depends on the text."""
    tokens = [(f"token-number-{n:04d}-abcdef", "write" if n % 2 else "read") for n in range(50)]
    table = TokenTable(tokens)   # type: ignore[arg-type]
    calls: list[tuple[int, int]] = []
    original = hmac.compare_digest

    def counting(a: bytes, b: bytes) -> bool:
        calls.append((len(a), len(b)))
        return original(a, b)

    monkeypatch.setattr(auth.hmac, "compare_digest", counting)
    for header in [f"Bearer {tokens[0][0]}", f"Bearer {tokens[-1][0]}", "Bearer wrong", "Bearer " + "x" * 5000,
                   None, f"Bearer {tokens[0][0][:-1]}"]:
        calls.clear()
        table.caller(header, "127.0.0.1")
        assert calls == [(32, 32)] * len(tokens)


# -- serve: the address and the file -------------------------------------------------------------

def serve(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "qsn3d.server.cli", "serve", "--port", "1", *args],
                          cwd=ROOT, capture_output=True, text=True, timeout=60, env={**os.environ, **(env or {})})


def test_serve_refuses_a_network_address_without_a_token_file(tmp_path: Path) -> None:
    done = serve("--host", "0.0.0.0", "--data", str(tmp_path / "data"))
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "--token-file" in done.stderr and "--insecure" in done.stderr


def test_serve_refuses_a_token_file_others_can_read(tmp_path: Path) -> None:
    path = token_file(tmp_path, mode=0o644)
    for args, env in [(["--token-file", str(path)], None), ([], {auth.ENVIRONMENT: str(path)})]:
        done = serve("--data", str(tmp_path / "data"), *args, env=env)
        assert done.returncode == 2 and done.stderr.count("\n") == 1 and "chmod 600" in done.stderr
        assert READ not in done.stderr


def test_insecure_serve_warns_on_every_start(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str],
                                             tmp_path: Path) -> None:
    import uvicorn

    started: list[dict[str, object]] = []
    monkeypatch.setattr(uvicorn, "run", lambda *a, **k: started.append(k))   # binds nothing
    monkeypatch.delenv(auth.ENVIRONMENT, raising=False)
    args = argparse.Namespace(host="0.0.0.0", port=8000, data=str(tmp_path), max_body=None, token_file=None,
                              insecure=True, rate_limit=None, access_log=False, workers=1)
    for _ in range(2):
        assert serve_cli.run(args) == 0
        assert "WARNING" in capsys.readouterr().err
    assert len(started) == 2
    assert serve_cli.is_loopback("127.0.0.2") and serve_cli.is_loopback("localhost")
    assert not serve_cli.is_loopback("0.0.0.0") and not serve_cli.is_loopback("::")


# -- over HTTP ---------------------------------------------------------------------------------

def write_routes(stored: str) -> list[tuple[str, str, dict[str, object]]]:
    return [("POST", "/scenes", {"json": SCENE}), ("DELETE", f"/scenes/{stored}", {}),
            ("PUT", f"/scenes/{stored}", {"json": SCENE}), ("PATCH", "/scenes", {"json": {}})]


def read_routes(stored: str) -> list[tuple[str, str, dict[str, object]]]:
    return [("GET", "/scenes", {}), ("GET", f"/scenes/{stored}", {}), ("GET", f"/scenes/{stored}/describe", {}),
            ("GET", f"/scenes/{stored}/facts", {}), ("GET", f"/diff?before={stored}&after={stored}", {}),
            ("POST", "/ask", {"json": {"question": "where is the stool?", "scene": stored}}),
            ("POST", "/ask", {"json": {"query": "is_categorized(O, stool)", "scene": stored}}),
            ("GET", "/openapi.json", {})]


@pytest.fixture(scope="module")
def stored(server: Server) -> str:
    response = httpx.post(server.url + "/scenes", json=SCENE, headers=bearer(WRITE), timeout=30)
    assert response.status_code == 201, response.text
    return response.json()["id"]


def test_health_and_the_page_need_no_token(server: Server) -> None:
    for path in ("/health", "/", "/static/app.js", "/static/style.css"):
        assert httpx.get(server.url + path, timeout=30).status_code == 200, path


def test_without_a_token_or_with_a_wrong_one_nothing_is_answered(server: Server, stored: str) -> None:
    before = httpx.get(server.url + "/scenes", headers=bearer(READ), timeout=30).json()
    for headers in ({}, bearer("not-a-token-of-this-service"), bearer(WRITE + "x"), {"Authorization": WRITE},
                    {"Authorization": f"Basic {WRITE}"}):
        for method, path, extra in write_routes(stored) + read_routes(stored):
            response = httpx.request(method, server.url + path, headers=headers, timeout=30, **extra)  # type: ignore[arg-type]
            assert response.status_code == 401, (method, path, headers, response.text)
            assert isinstance(response.json()["detail"], str)
            assert response.headers["www-authenticate"].startswith("Bearer")
            assert WRITE not in response.text
    assert httpx.get(server.url + "/scenes", headers=bearer(READ), timeout=30).json() == before


def test_a_read_token_reads_and_may_not_write(server: Server, stored: str) -> None:
    before = httpx.get(server.url + "/scenes", headers=bearer(READ), timeout=30).json()
    for method, path, extra in write_routes(stored):
        response = httpx.request(method, server.url + path, headers=bearer(READ), timeout=30, **extra)  # type: ignore[arg-type]
        assert response.status_code == 403, (method, path, response.text)
        assert "write token" in response.json()["detail"]
    for method, path, extra in read_routes(stored):
        response = httpx.request(method, server.url + path, headers=bearer(READ), timeout=30, **extra)  # type: ignore[arg-type]
        assert response.status_code == 200, (method, path, response.text)
    assert httpx.get(server.url + "/scenes", headers=bearer(READ), timeout=30).json() == before


def test_a_write_token_stores_and_deletes(server: Server) -> None:
    created = httpx.post(server.url + "/scenes", json=SCENE, headers=bearer(WRITE), timeout=30)
    assert created.status_code == 201
    identifier = created.json()["id"]
    assert httpx.get(f"{server.url}/scenes/{identifier}/describe", headers=bearer(WRITE), timeout=30
                     ).status_code == 200
    assert httpx.delete(f"{server.url}/scenes/{identifier}", headers=bearer(WRITE), timeout=30).status_code == 200
    assert httpx.get(f"{server.url}/scenes/{identifier}", headers=bearer(READ), timeout=30).status_code == 404


def test_tokens_never_appear_in_the_log(server: Server, stored: str) -> None:
    httpx.get(server.url + "/scenes", headers=bearer(READ), timeout=30)
    httpx.get(server.url + "/scenes", headers=bearer("a-wrong-token-that-is-long"), timeout=30)
    log = server.log.read_text()
    assert "GET /scenes" in log            # the access log is on, and names paths
    for token in (READ, WRITE, "a-wrong-token-that-is-long"):
        assert token not in log


def test_the_document_declares_the_bearer_scheme(server: Server) -> None:
    document = httpx.get(server.url + "/openapi.json", headers=bearer(READ), timeout=30).json()
    assert document["components"]["securitySchemes"]["bearer"]["scheme"] == "bearer"
    post = document["paths"]["/scenes"]["post"]
    assert {"401", "403", "429"} <= set(post["responses"]) and "write token" in post["description"]
    ask = document["paths"]["/ask"]["post"]
    assert "401" in ask["responses"] and "403" not in ask["responses"] and "read token" in ask["description"]
    assert document["paths"]["/health"]["get"]["security"] == []


def test_the_web_page_asks_for_a_token_and_sends_it(server: Server, stored: str, tmp_path: Path) -> None:
    """In Debian's Chromium (as tests/test_web_ui.py): the page gets 401, shows its token dialog, and
    with the token given lists the scenes and draws the pictures (fetched with the token)."""
    from tests.test_web_ui import CHROMIUM, CHROMIUM_ARGS, _sync_playwright, wait_for_pictures

    sync_playwright = _sync_playwright()
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=str(CHROMIUM), headless=True, args=CHROMIUM_ARGS)
        try:
            page = browser.new_page()
            page.set_default_timeout(90_000)
            page.goto(f"{server.url}/#/scene/{stored}")
            page.wait_for_selector("#token-dialog[open]")
            assert "token" in page.text_content("#token-reason")
            page.fill("#token-input", "a-wrong-token-for-the-page")
            page.click("#token-button")
            page.wait_for_function("() => document.getElementById('token-reason').textContent.includes('not one')")
            page.fill("#token-input", READ)
            page.click("#token-button")
            page.wait_for_function("() => document.body.dataset.ready === 'true'")
            page.wait_for_function("() => !['', '…'].includes(document.getElementById('narrative-a').textContent)")
            assert stored in page.text_content("#scene-list")
            wait_for_pictures(page, "picture-top", "picture-camera")
            assert page.evaluate("sessionStorage.getItem('qsn3d-token')") == READ
        finally:
            browser.close()
