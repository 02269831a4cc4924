"""Which policy servers the job service may connect to.

The main API and worker check `policy_server_url` before they hand an evaluation over, but this
service is the one that connects, and its job API can be called directly: it checks again, at
submission (422) and right before connecting (the job fails), after DNS resolution.

Policy servers are often on the same host or the lab's network (a GPU box), so loopback and private
addresses are allowed by default; what is never allowed is a URL with credentials in it, and
addresses no policy server has: link-local (cloud metadata at 169.254.169.254), unspecified,
multicast, reserved, and the metadata host names. With an allowlist (setting
`PROTOACT_SIM_POLICY_ALLOW`: comma-separated CIDR networks, addresses, host names or `*.suffix`),
only what it names is reached, and a name it does not list is refused without being resolved."""

from __future__ import annotations

import ipaddress
import socket
from urllib.parse import urlsplit

from .errors import SimError

NEVER = [ipaddress.ip_network(n) for n in (
    "0.0.0.0/8", "169.254.0.0/16", "224.0.0.0/4", "240.0.0.0/4", "255.255.255.255/32",
    "::/128", "fe80::/10", "ff00::/8")]
NEVER_NAMES = ("metadata", "metadata.google.internal", "instance-data", "instance-data.ec2.internal",
               "metadata.azure.com")


class PolicyUrlRefused(SimError):
    status = 422
    title = "Policy server URL not allowed"
    slug = "policy-url-refused"


def _allow_entries(allow: str) -> list[str]:
    return [a.strip().lower() for a in allow.split(",") if a.strip()]


def _name_allowed(host: str, entries: list[str]) -> bool:
    return any(host == e or (e.startswith("*.") and host.endswith(e[1:])) for e in entries)


def _networks(entries: list[str]) -> list[ipaddress.IPv4Network | ipaddress.IPv6Network]:
    nets = []
    for e in entries:
        try:
            nets.append(ipaddress.ip_network(e, strict=False))
        except ValueError:
            continue
    return nets


def check_policy_url(url: str, allow: str = "") -> None:
    """Raise PolicyUrlRefused unless `url` may be connected to under the policy above."""
    parts = urlsplit(url)
    if parts.scheme not in ("http", "https") or not parts.hostname:
        raise PolicyUrlRefused(f"policy server URL {url!r} is not an http(s) URL with a host")
    if parts.username is not None or parts.password is not None:
        raise PolicyUrlRefused("policy server URL must not carry credentials (user:password@)")
    host = parts.hostname.lower().rstrip(".")
    entries = _allow_entries(allow)
    literal = _literal(host)
    if entries and literal is None and not _name_allowed(host, entries):
        raise PolicyUrlRefused(f"policy server host {host!r} is not in the allowlist")
    if literal is None and host in NEVER_NAMES:
        raise PolicyUrlRefused(f"policy server host {host!r} is a metadata service name")
    if literal is not None:
        addresses = [literal]
    else:
        try:
            infos = socket.getaddrinfo(host, parts.port or (443 if parts.scheme == "https" else 80),
                                       type=socket.SOCK_STREAM)
        except socket.gaierror as exc:
            raise PolicyUrlRefused(f"policy server host {host!r} does not resolve ({exc.strerror})") from None
        addresses = [ipaddress.ip_address(info[4][0].split("%")[0]) for info in infos]
    nets = _networks(entries)
    for address in addresses:
        if any(address in n for n in NEVER):
            raise PolicyUrlRefused(f"policy server address {address} is never a policy server "
                                   "(link-local, unspecified, multicast or reserved)")
        if literal is not None and entries and not any(address in n for n in nets):
            raise PolicyUrlRefused(f"policy server address {address} is not in the allowlist")


def _literal(host: str) -> ipaddress.IPv4Address | ipaddress.IPv6Address | None:
    try:
        return ipaddress.ip_address(host.strip("[]"))
    except ValueError:
        pass
    try:  # decimal / hexadecimal / dotted-short IPv4 spellings ("2130706433", "0x7f.1")
        return ipaddress.ip_address(socket.inet_aton(host))
    except OSError:
        return None
