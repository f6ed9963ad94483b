"""The one exception of the BasinTwin client, and how it is built from a gRPC error.

Every failed call raises :class:`BasinTwinError`, carrying the gRPC status code, a sentence
for people and, when the server named one, the field at fault. The server words its
INVALID_ARGUMENT messages (docs/server.md; engine/cases/case_parser.cpp,
server/core/errors.cpp) as

    FIELD = VALUE: what is allowed          phases_deg = [0, 90]: allowed [0, 180] ...
    FIELD = VALUE is not allowed: ...       wave.tp = -1 is not allowed: must be > 0
    FIELD is missing: ...                   wave.hs is missing: ...

possibly after the request field that carried the spec and a colon
(``base_specs_json[0]: wave.tp = -1 is not allowed: ...``), and a spec with several
problems lists one per line. :func:`field_of` reads that: see its docstring for the rule.
"""

from __future__ import annotations

import re
from typing import List, Optional, Tuple

import grpc

__all__ = ["BasinTwinError", "field_of", "fields_of", "typed_field_of"]

# One field path: dotted names with optional indices, as the server writes them
# ("wave.tp", "base_specs_json[0]", "channels[1].dt", "gauges[3]").
_PATH = r"[A-Za-z_][A-Za-z0-9_]*(?:\[\d+\])*(?:\.[A-Za-z_][A-Za-z0-9_]*(?:\[\d+\])*)*"
# The request field the server puts in front of a spec's own message: "spec_json: ".
_PREFIX = re.compile(rf"^({_PATH}): ")
# The field a message is about: "PATH = ..." or "PATH is missing"; a few messages name
# several fields at once ("steepness_scales, spreading_deg, tp_s = all empty: ...").
_FIELD = re.compile(rf"^({_PATH}(?:, {_PATH})*)(?: = | is missing\b)")


# Codes whose message is the server's own sentence (gRPC's transport errors are not).
_SERVER_WORDED = frozenset({
    grpc.StatusCode.INVALID_ARGUMENT, grpc.StatusCode.OUT_OF_RANGE, grpc.StatusCode.NOT_FOUND,
    grpc.StatusCode.FAILED_PRECONDITION, grpc.StatusCode.RESOURCE_EXHAUSTED,
})


def _split_line(line: str) -> Tuple[Optional[str], Optional[str]]:
    """(innermost named field, outermost request prefix) of one message line."""
    rest = line.strip()
    prefix = None
    while True:
        named = _FIELD.match(rest)
        if named:
            return named.group(1), prefix
        stripped = _PREFIX.match(rest)
        if not stripped:
            return None, prefix
        if prefix is None:
            prefix = stripped.group(1)
        rest = rest[stripped.end():]


def typed_field_of(error: grpc.RpcError) -> Optional[str]:
    """The field the server named in the error's typed details, or None.

    The server sends a ``google.rpc.Status`` holding one ``google.rpc.BadRequest`` field
    violation in the ``grpc-status-details-bin`` trailer whenever its error names a field
    (docs/server.md, "Errors"); this reads it. An older server sends none: then
    :func:`field_of` reads the field from the message.
    """
    try:
        trailers = error.trailing_metadata() or ()
    except Exception:  # not a call error (e.g. a channel that never connected)
        return None
    for key, value in trailers:
        if key != "grpc-status-details-bin":
            continue
        from google.rpc import error_details_pb2, status_pb2  # generated beside basintwin.v1
        status = status_pb2.Status()
        try:
            status.ParseFromString(value)
        except Exception:
            return None
        for detail in status.details:
            bad_request = error_details_pb2.BadRequest()
            if detail.Unpack(bad_request) and bad_request.field_violations:
                return bad_request.field_violations[0].field or None
    return None


def field_of(message: str) -> Optional[str]:
    """The field a server message names, or None.

    The rule, on the message's first non-empty line: leading ``NAME: `` prefixes (the
    request field that carried a spec, e.g. ``spec_json: ``) are set aside; the field is
    the path written before `` = `` or `` is missing``. When no such path follows, the
    first prefix set aside is the field (``spec_json: the engine refused the spec: ...``
    gives ``spec_json``). Messages without either (``no run with id 4242``) give None.
    """
    for line in message.splitlines():
        if line.strip():
            named, prefix = _split_line(line)
            return named if named is not None else prefix
    return None


def fields_of(message: str) -> List[str]:
    """Every field named in a message, one per line in order (a spec with several
    problems has one line each); lines naming none are skipped."""
    fields = []
    for line in message.splitlines():
        named, prefix = _split_line(line)
        field = named if named is not None else prefix
        if field is not None and field not in fields:
            fields.append(field)
    return fields


def _sentence(text: str) -> str:
    text = text.rstrip(" \n")
    return text if not text or text.endswith(".") else text + "."


class BasinTwinError(Exception):
    """A call to a BasinTwin server failed, or the client refused bad input.

    Attributes:
        code: the ``grpc.StatusCode`` (INVALID_ARGUMENT for bad input, NOT_FOUND for
            unknown ids, FAILED_PRECONDITION for results of an unfinished run or pair,
            RESOURCE_EXHAUSTED, UNAUTHENTICATED, UNAVAILABLE, DEADLINE_EXCEEDED, ...).
        message: one sentence saying what went wrong (for bad input: the field, the value
            and what is allowed).
        field: the field at fault, as the server named it (``"wave.tp"``) or, for input
            the client checks itself, the name of the argument (``"phase_deg"``); None
            when the error is not about one field.
        fields: every field named (a spec with several problems names one per line).
        details: the server's message as received, unchanged ("" for client-side errors).
    """

    def __init__(self, code: grpc.StatusCode, message: str, field: Optional[str] = None,
                 details: str = "", fields: Optional[List[str]] = None):
        super().__init__(message)
        self.code = code
        self.message = message
        self.field = field
        self.fields = list(fields) if fields is not None else ([field] if field else [])
        self.details = details

    @property
    def code_name(self) -> str:
        """The status code's name: ``"INVALID_ARGUMENT"``."""
        return self.code.name

    def __str__(self) -> str:
        return f"{self.code.name}: {self.message}"

    def __repr__(self) -> str:
        return (f"BasinTwinError(code={self.code.name}, message={self.message!r}, "
                f"field={self.field!r})")

    @classmethod
    def invalid(cls, field: str, value: object, allowed: str) -> "BasinTwinError":
        """A client-side INVALID_ARGUMENT worded like the server's: ``field = value: allowed``."""
        return cls(grpc.StatusCode.INVALID_ARGUMENT, f"{field} = {value}: {allowed}", field)

    @classmethod
    def from_rpc_error(cls, error: grpc.RpcError, server: str, doing: str,
                       timeout_s: Optional[float] = None) -> "BasinTwinError":
        """Converts the ``grpc.RpcError`` of a call made while ``doing`` (e.g. "submitting
        the pair") to ``server``; the sentence follows the CLI's (docs/cli.md)."""
        code = error.code() if hasattr(error, "code") else grpc.StatusCode.UNKNOWN
        details = (error.details() if hasattr(error, "details") else str(error)) or ""
        S = grpc.StatusCode
        if code == S.UNAVAILABLE:
            lowered = details.lower()
            if "ssl" in lowered or "handshake" in lowered:
                message = (f"the TLS handshake with {server} failed (check tls_ca and that the "
                           "server speaks TLS).")
            elif (details and "connect" not in details and "DNS" not in details
                  and "Socket closed" not in details):
                message = (f"the server at {server} became unavailable while {doing}: "
                           f"{_sentence(details)}")
            else:
                message = (f"no BasinTwin server is answering at {server} (start one with "
                           "`basintwin-server serve`, or pass server= or set BASINTWIN_SERVER).")
        elif code == S.DEADLINE_EXCEEDED:
            limit = f" within {timeout_s:g} s" if timeout_s else " in time"
            message = (f"the server at {server} did not answer{limit} while {doing} "
                       "(raise timeout= for slow links).")
        elif code in (S.UNAUTHENTICATED, S.PERMISSION_DENIED):
            message = (f"the server at {server} refused the call: it needs a valid token "
                       "(token= or BASINTWIN_TOKEN).")
        elif code == S.UNIMPLEMENTED:
            message = (f"the server at {server} does not offer {doing} (it may be older than "
                       "this client).")
        elif code in (S.INTERNAL, S.UNKNOWN, S.DATA_LOSS):
            message = f"the server failed while {doing}: {_sentence(details)}"
        elif code == S.CANCELLED:
            message = (f"the server at {server} ended the call while {doing} (it may be "
                       "shutting down).")
        else:
            # INVALID_ARGUMENT, NOT_FOUND, FAILED_PRECONDITION, RESOURCE_EXHAUSTED: the
            # server's message already names the field, the value and what is allowed.
            message = _sentence(details)
        if code not in _SERVER_WORDED:
            return cls(code, message, None, details=details)
        fields = fields_of(details)
        field = typed_field_of(error) or field_of(details)
        if field is not None and field not in fields:
            fields.insert(0, field)
        return cls(code, message, field, details=details, fields=fields)
