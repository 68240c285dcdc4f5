"""Tell capture files apart by their content, never by their names."""

from __future__ import annotations

from typing import Literal

from sim.capture.c3dfile import HEADER_BYTES, MAGIC
from sim.capture.errors import CaptureError

Kind = Literal["c3d", "trc", "csv", "json"]
#: Bytes looked at to decide.
PEEK = 4096


def sniff(data: bytes) -> Kind:
    """``c3d`` (binary, header key 0x50 in its second byte), ``trc`` (text whose first line
    starts with PathFileType), ``json`` (text starting with ``{``) or ``csv`` (text whose
    first line has a comma).  Anything else is a one-line error saying what it looks like."""
    if len(data) >= 2 and data[1] == MAGIC and 1 <= data[0] <= 127 and b"\x00" in data[:PEEK]:
        return "c3d"
    head = data[:PEEK]
    if head.startswith(b"\xef\xbb\xbf"):
        head = head[3:]
    if b"\x00" in head:
        what = f"{len(data)} bytes" if len(data) < HEADER_BYTES else "binary data"
        raise CaptureError(f"not a C3D, TRC or CSV file: {what} without a C3D header")
    try:
        text = head.decode("utf-8")
    except UnicodeDecodeError as exc:
        # A cut in the middle of a character at the end of the peek is still text.
        if exc.start < len(head) - 3:
            raise CaptureError("not a C3D, TRC or CSV file: not UTF-8 text") from None
        text = head[: exc.start].decode("utf-8")
    stripped = text.lstrip()
    if not stripped:
        raise CaptureError("empty file")
    if stripped.startswith("PathFileType"):
        return "trc"
    if stripped.startswith("{"):
        return "json"
    if "," in stripped.splitlines()[0]:
        return "csv"
    first = stripped.splitlines()[0][:40]
    raise CaptureError(f"not a C3D, TRC or CSV file: it starts {first!r}")
