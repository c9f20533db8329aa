"""Who may call the service: bearer tokens from a token file, each with a role.

The file (``qsn3d serve --token-file FILE`` or ``$QSN3D_TOKEN_FILE``) holds one ``TOKEN ROLE``
pair a line; ``#`` starts a comment.  ``read`` may call every ``GET`` route, ``POST /ask`` and
``GET /diff``; ``write`` may call everything.  The file must not be readable by the group or by
other users (a token is a password): such a file is refused, as ssh refuses a private key.

A presented token is looked up in constant time: it is hashed (SHA-256) and compared with
``hmac.compare_digest`` against the digest of *every* known token, with no early exit, so the
time taken says nothing about which token, or how much of one, matched.  No token is ever
printed; :class:`TokenTable`'s ``repr`` names only how many there are.
"""

from __future__ import annotations

import hashlib
import hmac
import os
import stat
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

Role = Literal["read", "write"]
ROLES: tuple[Role, ...] = ("read", "write")
ENVIRONMENT = "QSN3D_TOKEN_FILE"
SHORTEST_TOKEN = 16     # characters: a shorter token is guessable, and refused

# Routes anyone may call (the load balancer's probe, the web page that then asks for a token).
PUBLIC_PATHS = ("/health", "/")
PUBLIC_PREFIXES = ("/static/",)
# Routes a read token may call besides GET and HEAD: they answer, they change nothing.
READ_POSTS = ("/ask",)


class TokenFileError(ValueError):
    """A token file that cannot be used (the reason names the line, never the token)."""


def _digest(token: str) -> bytes:
    return hashlib.sha256(token.encode("utf-8")).digest()


@dataclass(frozen=True)
class Caller:
    """Who a request comes from: the role of its token (``None``: no or an unknown token) and a key
    that names the client for the limits (the token's line number, else the client's address)."""

    role: Role | None
    key: str


class TokenTable:
    """The known tokens (as SHA-256 digests) and their roles."""

    def __init__(self, entries: Iterable[tuple[str, Role]]) -> None:
        self._entries: list[tuple[bytes, Role, str]] = [
            (_digest(token), role, f"token{number}") for number, (token, role) in enumerate(entries, 1)]
        if not self._entries:
            raise TokenFileError("the token file holds no token")

    def __repr__(self) -> str:
        return f"TokenTable({len(self._entries)} tokens)"

    def __len__(self) -> int:
        return len(self._entries)

    @classmethod
    def read(cls, path: str | os.PathLike[str]) -> TokenTable:
        """The tokens of the file at ``path``; refused if others can read it or a line is wrong."""
        path = Path(path)
        try:
            mode = path.stat().st_mode
        except OSError as error:
            raise TokenFileError(f"the token file {path} cannot be read: {error.strerror}") from None
        if not stat.S_ISREG(mode):
            raise TokenFileError(f"the token file {path} is not a file")
        if mode & (stat.S_IRWXG | stat.S_IRWXO):
            raise TokenFileError(f"the token file {path} is readable or writable by others "
                                 f"(mode {stat.S_IMODE(mode):04o}); chmod 600 it")
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as error:
            raise TokenFileError(f"the token file {path} cannot be read: {error}") from None
        return cls(parse(text, str(path)))

    def caller(self, authorization: str | None, address: str) -> Caller:
        """The caller a request's ``Authorization`` header names; every token is compared."""
        presented = bearer(authorization)
        digest = _digest(presented if presented is not None else "")
        role: Role | None = None
        key = ""
        for known, known_role, known_key in self._entries:
            if hmac.compare_digest(known, digest):   # no early exit: every entry is compared
                role, key = known_role, known_key
        if presented is None or role is None:
            return Caller(None, f"address:{address}")
        return Caller(role, key)


def parse(text: str, source: str = "the token file") -> list[tuple[str, Role]]:
    """``(token, role)`` pairs of a token file's text."""
    entries: list[tuple[str, Role]] = []
    seen: set[str] = set()
    for number, line in enumerate(text.splitlines(), 1):
        fields = line.split("#", 1)[0].split()
        if not fields:
            continue
        if len(fields) != 2 or fields[1] not in ROLES:
            raise TokenFileError(f"{source}, line {number}: expected 'TOKEN ROLE' with ROLE read or write")
        token, role = fields
        if len(token) < SHORTEST_TOKEN:
            raise TokenFileError(f"{source}, line {number}: a token must have at least {SHORTEST_TOKEN} characters")
        if token in seen:
            raise TokenFileError(f"{source}, line {number}: the same token is given twice")
        seen.add(token)
        entries.append((token, role))  # type: ignore[arg-type]
    return entries


def bearer(authorization: str | None) -> str | None:
    """The token of an ``Authorization: Bearer <token>`` header (RFC 6750), else None."""
    if not authorization:
        return None
    scheme, _, token = authorization.strip().partition(" ")
    token = token.strip()
    if scheme.lower() != "bearer" or not token or " " in token:
        return None
    return token


def is_public(method: str, path: str) -> bool:
    """Whether anyone may call the route: ``GET /health`` and the web page with its files."""
    return method in ("GET", "HEAD") and (path in PUBLIC_PATHS or path.startswith(PUBLIC_PREFIXES))


def needs_write(method: str, path: str) -> bool:
    """Whether the route changes something (or is not one a read token may call)."""
    return not (method in ("GET", "HEAD") or (method == "POST" and path in READ_POSTS))
