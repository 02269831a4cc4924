"""Operator commands: `python -m protoact_api.cli migrate | create-tenant | create-api-key |
create-integration | serve`. Keys and integrations belong to a tenant (`--tenant`, default `default`)."""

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
    t = sub.add_parser("create-tenant", help="create a tenant (an organisation; its rows are its own)")
    t.add_argument("--name", required=True)
    k = sub.add_parser("create-api-key", help="print a new API key (shown once)")
    k.add_argument("--name", required=True)
    k.add_argument("--scopes", default="lims", help="comma-separated: lims,reviewer,admin")
    k.add_argument("--tenant", default="default", help="tenant name or id")
    i = sub.add_parser("create-integration", help="print a reviewer integration's webhook secret (shown once)")
    i.add_argument("--name", required=True)
    i.add_argument("--tenant", default="default", help="tenant name or id")
    s = sub.add_parser("serve", help="run uvicorn")
    s.add_argument("--host", default=None)
    s.add_argument("--port", type=int, default=None)
    s.add_argument("--workers", type=int, default=1)
    args = parser.parse_args(argv)
    settings = get_settings()
    try:
        if args.cmd == "serve":
            settings.require_secrets("the API")
        if args.cmd == "migrate":
            migrate()
        elif args.cmd in ("create-tenant", "create-api-key", "create-integration"):
            from protoact.store.auth.service import AuthService
            from protoact.store.db import Database

            db = Database.from_settings(settings)
            with db.unit_of_work() as uow:
                svc = AuthService(uow.session)
                if args.cmd == "create-tenant":
                    row = svc.create_tenant(args.name)
                    out = {"id": str(row.id), "name": row.name}
                else:
                    tenant = svc.ensure_default_tenant() if args.tenant == "default" else svc.tenant(args.tenant)
                    if args.cmd == "create-api-key":
                        scopes = [s.strip() for s in args.scopes.split(",") if s.strip()]
                        row, key = svc.create_api_key(args.name, scopes, tenant_id=tenant.id)
                        out = {"id": str(row.id), "tenant": tenant.name, "key": key, "scopes": row.scopes}
                    else:
                        row, secret = svc.create_integration(args.name, tenant_id=tenant.id)
                        out = {"id": str(row.id), "tenant": tenant.name, "name": row.name, "secret": secret,
                               "webhook_path": f"/v1/webhooks/{row.id}/review-notes"}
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
