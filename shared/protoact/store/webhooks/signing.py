"""Standard Webhooks (https://www.standardwebhooks.com), through the `standardwebhooks` package:
headers `webhook-id`, `webhook-timestamp` (integer Unix seconds), `webhook-signature`
(`v1,<base64 HMAC-SHA256 over "id.timestamp.body">`, several separated by spaces during a secret
rotation). Used for incoming reviewer notes and outgoing callbacks alike, so both sides can use any
stock verifier. The timestamp must be a canonical integer within `tolerance_s` of now, both ways."""

from __future__ import annotations

import re
import time
from collections.abc import Iterable, Mapping
from datetime import UTC, datetime

from standardwebhooks import Webhook, WebhookVerificationError

from protoact.errors import Unauthorized

MAX_ID_LENGTH = 200
_CANONICAL_TIMESTAMP = re.compile(r"(0|[1-9][0-9]{0,11})")
_ID = re.compile(r"[\x21-\x7e]{1,200}")  # printable ASCII, no spaces (the column holds 200)


def _webhook(secret: str) -> Webhook:
    # `whsec_<base64>` is the standard form; older secrets (plain text) are used as raw bytes.
    return Webhook(secret) if secret.startswith("whsec_") else Webhook(secret.encode("utf-8"))


def sign_headers(secrets: Iterable[str], msg_id: str, body: bytes, *, now: float | None = None) -> dict[str, str]:
    ts = int(time.time() if now is None else now)
    stamp = datetime.fromtimestamp(ts, tz=UTC)
    signatures = " ".join(_webhook(s).sign(msg_id, stamp, body) for s in secrets)
    if not signatures:
        raise ValueError("no webhook secret to sign with")
    return {"webhook-id": msg_id, "webhook-timestamp": str(ts), "webhook-signature": signatures}


def verify_headers(headers: Mapping[str, str], *, tolerance_s: float, now: float | None = None) -> tuple[str, int]:
    """Check the headers' form and the timestamp window (before any secret is looked up, so the
    answer says nothing about which integrations exist). Returns (id, timestamp)."""
    h = {k.lower(): v for k, v in headers.items()}
    msg_id, ts, sig = h.get("webhook-id"), h.get("webhook-timestamp"), h.get("webhook-signature")
    if not (msg_id and ts and sig):
        raise Unauthorized("missing Standard Webhooks headers: webhook-id, webhook-timestamp, webhook-signature")
    if not _ID.fullmatch(msg_id):
        raise Unauthorized(f"webhook-id must be 1 to {MAX_ID_LENGTH} printable ASCII characters without spaces")
    if not _CANONICAL_TIMESTAMP.fullmatch(ts):
        raise Unauthorized("webhook-timestamp must be whole Unix seconds written as a plain integer")
    skew = int(ts) - (time.time() if now is None else now)
    if abs(skew) > tolerance_s:
        which = "in the future" if skew > 0 else "stale"
        raise Unauthorized(f"webhook-timestamp is {which}: {abs(skew):.0f}s away from now "
                           f"(tolerance {tolerance_s:.0f}s)")
    return msg_id, int(ts)


def verify_signature(secrets: Iterable[str], headers: Mapping[str, str], body: bytes, *,
                     tolerance_s: float) -> None:
    """Accept when any of `secrets` made any of the signatures. One message for every failure."""
    verify_headers(headers, tolerance_s=tolerance_s)
    h = {k.lower(): v for k, v in headers.items()}
    for secret in secrets:
        try:
            # The package checks a 5-minute window itself; ours (checked above) is the one that counts.
            _webhook(secret).verify(body, h, json_parse=False)
            return
        except WebhookVerificationError as exc:
            if "timestamp" in str(exc).lower():
                raise Unauthorized(f"webhook-timestamp refused: {exc}") from None
        except (ValueError, TypeError):  # an unusable stored secret never verifies
            continue
    raise Unauthorized("webhook signature verification failed")
