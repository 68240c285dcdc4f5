"""Coach API tokens: random, shown once, stored only as a SHA-256 digest."""

from __future__ import annotations

import hashlib
import secrets

from sqlmodel import Session

from app.models import Coach


def hash_token(token: str) -> str:
    return hashlib.sha256(token.encode()).hexdigest()


def create_coach(session: Session, name: str) -> tuple[Coach, str]:
    """A new coach and his token (the only time the token exists in clear)."""
    token = "ds_" + secrets.token_urlsafe(32)
    coach = Coach(name=name, token_hash=hash_token(token))
    session.add(coach)
    session.commit()
    session.refresh(coach)
    return coach, token
