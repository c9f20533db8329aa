"""``qsn3d serve``: the HTTP service (FastAPI on uvicorn) over the scene store."""

from __future__ import annotations

import argparse
import ipaddress
import json
import os
import socket
import sys

from qsn3d.server.store import SceneStore, add_store_option, default_data_dir, is_postgres_url


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("serve", help="run the HTTP service (OpenAPI docs at /docs)")
    parser.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1)")
    parser.add_argument("--port", type=int, default=8000, help="port (default 8000)")
    add_store_option(parser, ", shared by every worker")
    parser.add_argument("--max-body", metavar="BYTES", type=int, default=None,
                        help="largest request body accepted; larger ones get 413 (default 64 MiB)")
    parser.add_argument("--token-file", metavar="FILE", default=None,
                        help="'TOKEN ROLE' lines (ROLE read or write; chmod 600): every request but GET /health and "
                             "the web page then needs 'Authorization: Bearer TOKEN' (default $QSN3D_TOKEN_FILE)")
    parser.add_argument("--insecure", action="store_true",
                        help="allow a non-loopback --host without a token file (anyone who can reach it may write)")
    parser.add_argument("--rate-limit", metavar="N", type=float, default=None,
                        help="at most N requests a second per token (per address without tokens); "
                             "beyond, 429 with Retry-After (default: no limit)")
    parser.add_argument("--workers", metavar="N", type=int, default=1,
                        help="uvicorn worker processes over the same data directory (default 1); each follows "
                             "the others' writes before it answers")
    parser.add_argument("--access-log", action="store_true", help="log every request (never its headers)")
    parser.set_defaults(func=run)


def is_loopback(host: str) -> bool:
    """Whether every address ``host`` names is a loopback one (127.0.0.0/8, ::1)."""
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        pass
    try:
        addresses = {info[4][0] for info in socket.getaddrinfo(host, None)}
    except OSError:
        return False
    return bool(addresses) and all(ipaddress.ip_address(a.split("%")[0]).is_loopback for a in addresses)


def run(args: argparse.Namespace) -> int:
    import uvicorn
    from qsn3d.server.app import DEFAULT_MAX_BODY, SETTINGS_VARIABLE
    from qsn3d.server.auth import ENVIRONMENT, TokenTable

    if not 0 < args.port < 65536:
        raise ValueError(f"--port must be in 1..65535, got {args.port}")
    max_body = DEFAULT_MAX_BODY if args.max_body is None else args.max_body
    if max_body <= 0:
        raise ValueError("--max-body must be positive")
    if not 1 <= args.workers <= 64:
        raise ValueError(f"--workers must be in 1..64, got {args.workers}")
    if args.rate_limit is not None and not 0 < args.rate_limit < float("inf"):
        raise ValueError(f"--rate-limit must be a positive number of requests a second, got {args.rate_limit}")
    token_file = args.token_file or os.environ.get(ENVIRONMENT) or None
    if token_file is not None:
        token_file = os.path.abspath(token_file)
        TokenTable.read(token_file)          # refused here, once, with one line on stderr
    elif not is_loopback(args.host):
        if not args.insecure:
            raise ValueError(f"--host {args.host} is not a loopback address: give --token-file FILE "
                             "(or --insecure to let anyone who can reach it store and delete scenes)")
    if token_file is None and args.insecure and not is_loopback(args.host):
        print(f"qsn3d: WARNING: serving {args.host} without tokens (--insecure): anyone who can reach "
              f"port {args.port} may store, delete and query scenes", file=sys.stderr, flush=True)
    if args.data is not None and is_postgres_url(args.data):
        SceneStore.open(args.data).close()      # reachable, tables created: refused here with one line
    settings = {"data": str(args.data or default_data_dir()), "max_body": max_body, "token_file": token_file,
                "rate_limit": args.rate_limit}
    os.environ[SETTINGS_VARIABLE] = json.dumps(settings)
    options = {"factory": True, "host": args.host, "port": args.port, "access_log": args.access_log,
               "log_level": "info" if args.access_log else "warning", "timeout_graceful_shutdown": 5}
    if args.workers == 1:
        uvicorn.run("qsn3d.server.app:app_from_settings", **options)
    else:  # a socket per worker (SO_REUSEPORT): connections spread over the workers (server/workers.py)
        from qsn3d.server.workers import run_workers

        run_workers("qsn3d.server.app:app_from_settings", workers=args.workers, **options)
    return 0
