"""The embedded broker's transport: kombu's SQLAlchemy transport, polling 5x a second.

kombu hands every SQLAlchemy transport option to ``create_engine``, so the usual
``polling_interval`` option cannot be given; this subclass sets it instead (the default,
1 s, would add up to a second to every job's start).
"""

from __future__ import annotations

from kombu.transport import TRANSPORT_ALIASES
from kombu.transport.sqlalchemy import Transport as SQLAlchemyTransport

SCHEME = "downswing-sqla"


class Transport(SQLAlchemyTransport):
    polling_interval = 0.2


TRANSPORT_ALIASES.setdefault(SCHEME, f"{__name__}:Transport")
