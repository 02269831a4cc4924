"""Outbound URLs that users give us (callback URLs, policy servers): checked when they are
registered and again right before every request, after DNS resolution, and the request then goes
to the very address that was checked (no second lookup for a rebinding DNS server to answer
differently). No redirects are followed.

Policy: http(s) only, no `user:password@`. With an allowlist (CIDR networks, addresses, host names,
`*.suffix`), only what it names is reached, and a name it does not list is refused without being
resolved. Without one, every address a name resolves to must be outside the denylist: private,
loopback, link-local (cloud metadata at 169.254.169.254), carrier-grade NAT, multicast, reserved,
unspecified, IPv6 unique-local and the metadata host names, plus what the `deny` setting adds."""

from __future__ import annotations

import ipaddress
import socket
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any
from urllib.parse import urlsplit, urlunsplit

from protoact.errors import InputError

IPAddress = ipaddress.IPv4Address | ipaddress.IPv6Address
IPNetwork = ipaddress.IPv4Network | ipaddress.IPv6Network

DENIED_NETWORKS = [ipaddress.ip_network(n) for n in (
    "0.0.0.0/8", "10.0.0.0/8", "100.64.0.0/10", "127.0.0.0/8", "169.254.0.0/16", "172.16.0.0/12", "192.0.0.0/24",
    "192.0.2.0/24", "192.88.99.0/24", "192.168.0.0/16", "198.18.0.0/15", "198.51.100.0/24", "203.0.113.0/24",
    "224.0.0.0/4", "240.0.0.0/4", "255.255.255.255/32", "::/128", "::1/128", "::ffff:0:0/96", "64:ff9b::/96",
    "100::/64", "2001:db8::/32", "fc00::/7", "fe80::/10", "ff00::/8")]
DENIED_NAMES = ("localhost", "*.localhost", "metadata", "metadata.google.internal", "*.internal",
                "instance-data", "instance-data.ec2.internal", "metadata.azure.com", "*.local")


class OutboundRefused(InputError):
    code = "outbound_url_refused"
    title = "URL not allowed"


@dataclass(frozen=True)
class Target:
    """A checked URL and the address to connect to."""

    url: str
    host: str
    address: str | None  # None: not resolved yet (registration without resolution)
    port: int

    def pinned_url(self) -> str:
        """The URL with the checked address in place of the host name (send `Host: host`)."""
        if self.address is None:
            return self.url
        parts = urlsplit(self.url)
        host = f"[{self.address}]" if ":" in self.address else self.address
        netloc = f"{host}:{parts.port}" if parts.port else host
        return urlunsplit((parts.scheme, netloc, parts.path or "/", parts.query, ""))


def _literal_ip(host: str) -> IPAddress | None:
    try:
        return ipaddress.ip_address(host.strip("[]"))
    except ValueError:
        pass
    try:  # the forms inet_aton and so every resolver accept: 2130706433, 0x7f.1, 127.1
        return ipaddress.ip_address(socket.inet_aton(host))
    except (OSError, ValueError):
        return None


def _name_matches(host: str, patterns: Iterable[str]) -> bool:
    for p in patterns:
        p = p.lower().rstrip(".")
        if (p.startswith("*.") and (host.endswith(p[1:]) or host == p[2:])) or host == p:
            return True
    return False


class OutboundPolicy:
    def __init__(self, allow: Iterable[str] = (), deny: Iterable[str] = ()):
        self.allow_networks, self.allow_names = self._split(allow)
        deny_networks, deny_names = self._split(deny)
        self.deny_networks = DENIED_NETWORKS + deny_networks
        self.deny_names = list(DENIED_NAMES) + deny_names

    @classmethod
    def from_settings(cls, settings: Any) -> OutboundPolicy:
        return cls(settings.effective_outbound_allow, settings.outbound_deny)

    @staticmethod
    def _split(entries: Iterable[str]) -> tuple[list[IPNetwork], list[str]]:
        networks: list[IPNetwork] = []
        names: list[str] = []
        for e in entries:
            e = e.strip()
            if not e:
                continue
            try:
                networks.append(ipaddress.ip_network(e, strict=False))
            except ValueError:
                names.append(e.lower())
        return networks, names

    @property
    def allowlist(self) -> bool:
        return bool(self.allow_networks or self.allow_names)

    def _address_ok(self, ip: IPAddress) -> bool:
        if isinstance(ip, ipaddress.IPv6Address) and ip.ipv4_mapped:
            ip = ip.ipv4_mapped
        if self.allowlist:
            return any(ip in n for n in self.allow_networks)
        return not any(ip in n for n in self.deny_networks)

    def check(self, url: str, *, resolve: bool, pointer: str = "") -> Target:
        """Refuse (OutboundRefused, a 422) or return the target, resolved when `resolve`."""
        def refuse(why: str) -> OutboundRefused:
            return OutboundRefused(f"{url!r} is not allowed: {why}", details=[{"pointer": pointer, "message": why}])

        try:
            parts = urlsplit(url)
            port = parts.port or (443 if parts.scheme == "https" else 80)
        except ValueError as exc:
            raise refuse(f"not a URL ({exc})") from None
        if parts.scheme not in ("http", "https"):
            raise refuse("only http and https URLs")
        if parts.username is not None or parts.password is not None or "@" in parts.netloc:
            raise refuse("credentials in the URL (user:password@) are not accepted")
        host = (parts.hostname or "").lower().rstrip(".")
        if not host:
            raise refuse("no host")
        ip = _literal_ip(host)
        if ip is not None:
            if not self._address_ok(ip):
                raise refuse(f"address {ip} is in a refused range")
            return Target(url, host, str(ip), port)
        if self.allowlist:
            if not _name_matches(host, self.allow_names):
                raise refuse(f"host {host!r} is not on the outbound allowlist")
        elif _name_matches(host, self.deny_names):
            raise refuse(f"host {host!r} is refused")
        if not resolve:
            return Target(url, host, None, port)
        try:
            infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
        except OSError as exc:
            raise refuse(f"host {host!r} does not resolve ({exc.strerror or exc})") from None
        addresses = [ipaddress.ip_address(info[4][0].split("%", 1)[0]) for info in infos]
        # Allowlisted names are trusted to resolve where the operator meant; other names must
        # resolve only to allowed addresses (every one of them, so a mixed answer is refused).
        if not (self.allowlist and _name_matches(host, self.allow_names)):
            bad = [a for a in addresses if not self._address_ok(a)]
            if bad or not addresses:
                raise refuse(f"host {host!r} resolves to a refused address ({bad[0] if bad else 'none'})")
        return Target(url, host, str(addresses[0]), port)


def post_json(policy: OutboundPolicy, url: str, *, content: bytes, headers: dict[str, str], timeout: float) -> Any:
    """POST to a user-given URL: checked and resolved now, sent to the checked address, no redirects."""
    import httpx

    target = policy.check(url, resolve=True)
    extensions = {"sni_hostname": target.host} if url.startswith("https") else {}
    with httpx.Client(timeout=timeout, follow_redirects=False) as client:
        return client.post(target.pinned_url(), content=content, headers={**headers, "Host": _host_header(target)},
                           extensions=extensions)


def _host_header(target: Target) -> str:
    parts = urlsplit(target.url)
    return parts.netloc.rsplit("@", 1)[-1]
