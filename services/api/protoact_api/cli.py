"""Operator commands: `python -m protoact_api.cli migrate | create-api-key | create-integration | serve`."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from protoact.errors import ProtoActError

from protoact_api.settings import get_settings

REPO_ROOT = Path(__file__).resolve().parents[3]


def migrate(revision: str = "head") -> None:
    from alembic import command
    from alembic.config import Config

    cfg = Config(str(REPO_ROOT / "alembic.ini"))
    cfg.attributes["url"] = get_settings().database_url
    command.upgrade(cfg, revision)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="protoact-api")
    sub = parser.add_subparsers(dest="cmd", required=True)
    sub.add_parser("migrate", help="alembic upgrade head on PROTOACT_DATABASE_URL")
    k = sub.add_parser("create-api-key", help="print a new API key (shown once)")
    k.add_argument("--name", required=True)
    k.add_argument("--scopes", default="lims", help="comma-separated: lims,reviewer,admin")
    i = sub.add_parser("create-integration", help="print a reviewer integration's webhook secret (shown once)")
    i.add_argument("--name", required=True)
    s = sub.add_parser("serve", help="run uvicorn")
    s.add_argument("--host", default=None)
    s.add_argument("--port", type=int, default=None)
    s.add_argument("--workers", type=int, default=1)
    args = parser.parse_args(argv)
    settings = get_settings()
    try:
        if args.cmd == "migrate":
            migrate()
        elif args.cmd in ("create-api-key", "create-integration"):
            from protoact.store.auth.service import AuthService
            from protoact.store.db import Database

            db = Database.from_settings(settings)
            with db.unit_of_work() as uow:
                svc = AuthService(uow.session)
                if args.cmd == "create-api-key":
                    row, key = svc.create_api_key(args.name, [s.strip() for s in args.scopes.split(",") if s.strip()])
                    out = {"id": str(row.id), "key": key, "scopes": row.scopes}
                else:
                    row, secret = svc.create_integration(args.name)
                    out = {"id": str(row.id), "name": row.name, "secret": secret}
                uow.commit()
            db.dispose()
            print(json.dumps(out))
        elif args.cmd == "serve":
            import uvicorn

            uvicorn.run("protoact_api.app:app_factory", factory=True, host=args.host or settings.api_host,
                        port=args.port or settings.api_port, workers=args.workers, log_level="info")
    except ProtoActError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
