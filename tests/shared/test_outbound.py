"""The outbound URL policy without any network: every host here is an address, a refused name, or a
name refused by the allowlist before resolution (a guard fails the test if anything is resolved)."""

from __future__ import annotations

import socket

import pytest
from protoact.outbound import OutboundPolicy, OutboundRefused


@pytest.fixture
def no_dns(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError(f"tried to resolve {args[0]!r}")

    monkeypatch.setattr(socket, "getaddrinfo", refuse)


@pytest.mark.parametrize("url", [
    "http://169.254.169.254/latest/meta-data/", "http://127.0.0.1:6379/", "http://[::1]/", "http://2130706433/",
    "http://0x7f.0.0.1/", "http://127.1/", "http://017700000001/", "http://10.0.0.1/", "http://172.16.5.4/",
    "http://192.168.1.1/", "http://100.64.0.1/", "http://[fe80::1]/", "http://[fd12::1]/",
    "http://[::ffff:169.254.169.254]/", "http://0.0.0.0/", "http://metadata.google.internal/",
    "http://metadata/", "http://localhost/", "http://anything.localhost/", "http://printer.local/",
    "http://user:secret@93.184.216.34/", "ftp://93.184.216.34/", "file:///etc/passwd", "http:///nohost",
])
def test_default_policy_refuses_private_and_special_targets(url, no_dns):
    with pytest.raises(OutboundRefused):
        OutboundPolicy().check(url, resolve=True)


def test_public_address_literal_passes_and_is_pinned(no_dns):
    target = OutboundPolicy().check("https://93.184.216.34:8443/hook?x=1", resolve=True)
    assert target.address == "93.184.216.34" and target.pinned_url() == "https://93.184.216.34:8443/hook?x=1"


def test_allowlist_refuses_unlisted_names_without_resolving(no_dns):
    policy = OutboundPolicy(allow=["127.0.0.0/8", "::1/128", "lims.example.org", "*.partner.example"])
    for url in ("http://example.com/", "http://lims.example.org.evil.test/", "http://93.184.216.34/",
                "http://10.0.0.1/"):
        with pytest.raises(OutboundRefused):
            policy.check(url, resolve=True)
    assert policy.check("http://127.0.0.1:9/x", resolve=True).address == "127.0.0.1"
    assert policy.check("http://[::1]:9/x", resolve=True).address == "::1"
    # Allowlisted names pass registration without a lookup.
    assert policy.check("https://hooks.partner.example/x", resolve=False).address is None


def test_denylist_setting_adds_to_the_built_in_one(no_dns):
    with pytest.raises(OutboundRefused):
        OutboundPolicy(deny=["93.184.216.0/24"]).check("http://93.184.216.34/", resolve=True)
