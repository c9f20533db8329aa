"""``qsn3d serve``: the HTTP service (FastAPI on uvicorn) over the scene store."""

from __future__ import annotations

import argparse

from qsn3d.server.store import default_data_dir


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("serve", help="run the HTTP service (OpenAPI docs at /docs)")
    parser.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1)")
    parser.add_argument("--port", type=int, default=8000, help="port (default 8000)")
    parser.add_argument("--data", metavar="DIR", default=None,
                        help=f"the scene store's directory (default {default_data_dir()})")
    parser.add_argument("--max-body", metavar="BYTES", type=int, default=None,
                        help="largest request body accepted; larger ones get 413 (default 64 MiB)")
    parser.add_argument("--access-log", action="store_true", help="log every request")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import uvicorn
    from qsn3d.server.app import DEFAULT_MAX_BODY, create_app

    if not 0 < args.port < 65536:
        raise ValueError(f"--port must be in 1..65535, got {args.port}")
    max_body = DEFAULT_MAX_BODY if args.max_body is None else args.max_body
    if max_body <= 0:
        raise ValueError("--max-body must be positive")
    app = create_app(args.data or default_data_dir(), max_body=max_body)
    uvicorn.run(app, host=args.host, port=args.port, log_level="warning", access_log=args.access_log,
                timeout_graceful_shutdown=5)
    return 0
