"""`srs secure init DIR`: a local certificate authority and one certificate and key per process, and the
checks every process runs on its own credentials before it opens a session (missing, wrongly
permissioned, expired, not issued by the CA, not its name): a clear one-line error instead of a
TLS handshake that fails somewhere else later.

Each certificate's common name is the identity the router's access control matches on.
"""

from __future__ import annotations

import datetime as dt
import ipaddress
import os
import stat
from dataclasses import dataclass
from pathlib import Path

from cryptography import x509
from cryptography.exceptions import InvalidSignature
from cryptography.hazmat.primitives import hashes, serialization
from cryptography.hazmat.primitives.asymmetric import ec
from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

from shared.errors import DomainError
from shared.messages.errors import ErrorCode

CA = "ca"
FILE_MODE = 0o600
DIR_MODE = 0o700
DEFAULT_HOSTS = ("localhost", "127.0.0.1", "router")  # router: its name on a compose network


class CredentialError(DomainError):
    """A credential that cannot be used, with what to do about it."""

    code: ErrorCode = "bad_request"


@dataclass(frozen=True)
class Credential:
    """What one process needs for mutual TLS: the CA certificate, its own certificate and key (paths)."""

    name: str
    ca: Path
    cert: Path
    key: Path


def _write(path: Path, data: bytes) -> None:
    """Create `path` with mode 0600 from the start (never readable by others, not even briefly)."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, FILE_MODE)
    with os.fdopen(fd, "wb") as f:
        f.write(data)
    os.chmod(path, FILE_MODE)


def _key_bytes(key: ec.EllipticCurvePrivateKey) -> bytes:
    return key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8, serialization.NoEncryption())


def _name(cn: str) -> x509.Name:
    return x509.Name([x509.NameAttribute(NameOID.ORGANIZATION_NAME, "srs-zenoh"), x509.NameAttribute(NameOID.COMMON_NAME, cn)])


def _sans(hosts: tuple[str, ...]) -> list[x509.GeneralName]:
    out: list[x509.GeneralName] = []
    for h in hosts:
        try:
            out.append(x509.IPAddress(ipaddress.ip_address(h)))
        except ValueError:
            out.append(x509.DNSName(h))
    return out


def _load_ca(directory: Path) -> tuple[x509.Certificate, ec.EllipticCurvePrivateKey]:
    cert = x509.load_pem_x509_certificate((directory / f"{CA}.pem").read_bytes())
    key = serialization.load_pem_private_key((directory / f"{CA}.key").read_bytes(), password=None)
    assert isinstance(key, ec.EllipticCurvePrivateKey)
    return cert, key


def make_ca(directory: Path, days: int) -> None:
    """A new self-signed certificate authority in DIR/ca.pem and DIR/ca.key."""
    key = ec.generate_private_key(ec.SECP256R1())
    now = dt.datetime.now(dt.UTC)
    cert = (x509.CertificateBuilder().subject_name(_name("srs-zenoh local CA")).issuer_name(_name("srs-zenoh local CA"))
            .public_key(key.public_key()).serial_number(x509.random_serial_number())
            .not_valid_before(now - dt.timedelta(minutes=5)).not_valid_after(now + dt.timedelta(days=days))
            .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
            .add_extension(x509.KeyUsage(False, False, False, False, False, True, True, False, False), critical=True)
            .sign(key, hashes.SHA256()))
    _write(directory / f"{CA}.key", _key_bytes(key))
    _write(directory / f"{CA}.pem", cert.public_bytes(serialization.Encoding.PEM))


def issue(directory: Path, name: str, days: int, hosts: tuple[str, ...] = DEFAULT_HOSTS) -> Credential:
    """A certificate with common name `name` (client and server use, valid for `hosts`), signed by DIR's CA."""
    ca_cert, ca_key = _load_ca(directory)
    key = ec.generate_private_key(ec.SECP256R1())
    now = dt.datetime.now(dt.UTC)
    cert = (x509.CertificateBuilder().subject_name(_name(name)).issuer_name(ca_cert.subject)
            .public_key(key.public_key()).serial_number(x509.random_serial_number())
            .not_valid_before(now - dt.timedelta(minutes=5)).not_valid_after(now + dt.timedelta(days=days))
            .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
            .add_extension(x509.SubjectAlternativeName(_sans(hosts)), critical=False)
            .add_extension(x509.ExtendedKeyUsage([ExtendedKeyUsageOID.SERVER_AUTH, ExtendedKeyUsageOID.CLIENT_AUTH]), critical=False)
            .sign(ca_key, hashes.SHA256()))
    _write(directory / f"{name}.key", _key_bytes(key))
    _write(directory / f"{name}.pem", cert.public_bytes(serialization.Encoding.PEM))
    return credential_paths(directory, name)


def init(directory: Path, names: list[str], days: int = 365, hosts: tuple[str, ...] = DEFAULT_HOSTS,
         new_ca: bool = True) -> list[Credential]:
    """Make (or, with new_ca False, re-issue under the existing CA) a certificate and key for every name."""
    directory.mkdir(parents=True, exist_ok=True)
    os.chmod(directory, DIR_MODE)
    if new_ca or not (directory / f"{CA}.pem").exists():
        make_ca(directory, days)
    return [issue(directory, n, days, hosts) for n in names]


def credential_paths(directory: Path, name: str) -> Credential:
    return Credential(name, directory / f"{CA}.pem", directory / f"{name}.pem", directory / f"{name}.key")


def _check_file(path: Path, what: str) -> bytes:
    if not path.is_file():
        raise CredentialError(f"{what} {path} is missing (make it with `srs secure init {path.parent}`)")
    mode = stat.S_IMODE(path.stat().st_mode)
    if mode & 0o077:
        raise CredentialError(f"{what} {path} is readable by others (mode {mode:o}); chmod 600 {path}")
    return path.read_bytes()


def check(directory: Path, name: str, now: dt.datetime | None = None) -> Credential:
    """The credential of `name` in DIR if every file is there, mode 0600, in date, issued by the CA and called `name`."""
    cred = credential_paths(directory, name)
    now = now or dt.datetime.now(dt.UTC)
    try:
        ca = x509.load_pem_x509_certificate(_check_file(cred.ca, "CA certificate"))
        cert = x509.load_pem_x509_certificate(_check_file(cred.cert, f"certificate of {name}"))
        key = serialization.load_pem_private_key(_check_file(cred.key, f"key of {name}"), password=None)
    except ValueError as exc:
        raise CredentialError(f"a credential of {name} in {directory} is not PEM: {exc}") from None
    for c, what in ((ca, f"CA certificate {cred.ca}"), (cert, f"certificate {cred.cert}")):
        if now < c.not_valid_before_utc:
            raise CredentialError(f"{what} is not valid before {c.not_valid_before_utc:%Y-%m-%d %H:%M} UTC")
        if now > c.not_valid_after_utc:
            raise CredentialError(f"{what} expired on {c.not_valid_after_utc:%Y-%m-%d %H:%M} UTC; "
                                  f"renew it with `srs secure init {directory} --keep-ca`")
    try:
        cert.verify_directly_issued_by(ca)
    except (ValueError, TypeError, InvalidSignature):
        raise CredentialError(f"certificate {cred.cert} was not issued by the CA in {cred.ca}") from None
    cns = [a.value for a in cert.subject.get_attributes_for_oid(NameOID.COMMON_NAME)]
    if cns != [name]:
        raise CredentialError(f"certificate {cred.cert} is for {cns}, not {name!r}")
    if key.public_key().public_numbers() != cert.public_key().public_numbers():  # type: ignore[union-attr]
        raise CredentialError(f"key {cred.key} does not belong to certificate {cred.cert}")
    return cred
