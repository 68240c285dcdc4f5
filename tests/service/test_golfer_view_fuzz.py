"""Fuzzing (hypothesis) of the invitation, invite, revoke and golfer's own routes on each
backend: any form and any id gets a 2xx, 3xx or 4xx, never a 500, and a refused request stores
nothing (no account, no invitation, no session)."""

from __future__ import annotations

from urllib.parse import quote

import pytest
from hypothesis import example, given
from hypothesis import strategies as st
from sqlmodel import Session

from app.crud.golfer_access import create_invitation, golfer_account, revoke_access
from app.dashboard.auth import COOKIE
from app.db import get_engine
from app.models import Coach, Golfer
from tests.service.test_golfer_view import GOLFER_PASSWORD, Academy, unique_email
from tests.service.test_signin_fuzz import FUZZ, TEXT
from tests.utils.api import Api
from tests.utils.services import service_env

#: Stands for a live invitation, made afresh for the example.
LIVE = "<a live invitation>"
IDS = st.one_of(TEXT, st.integers(-5, 2**33).map(str))


@pytest.fixture(scope="module", params=["embedded", "postgres+redis"])
def fuzzed(request, tmp_path_factory):
    urls = ()
    if request.param == "postgres+redis":
        urls = (request.getfixturevalue("postgres_url"), request.getfixturevalue("redis_url"))
    api = Api(service_env(tmp_path_factory.mktemp("golfer-fuzz") / "data", *urls))
    academy = Academy(api)
    _, golfer_cookie = academy.golfer_cookie()
    yield academy, golfer_cookie
    api.close()


def _check(api: Api, before: dict[str, int], r) -> None:
    assert r.status_code < 500, (r.status_code, r.text[:300])
    if r.status_code >= 400:
        assert api.rows() == before, r.text[:300]


def _db(academy: Academy, act):
    """``act(session, coach, golfer)`` on the other golfer, in a session of its own that ends
    before the next request (on SQLite an open transaction holds the write lock)."""
    with Session(get_engine(academy.api.settings), expire_on_commit=False) as s:
        coach, golfer = s.get(Coach, academy.coach_id), s.get(Golfer, academy.other["id"])
        out = act(s, coach, golfer)
        s.commit()
        return out


def _invitation(academy: Academy) -> str:
    return _db(academy, lambda s, c, g: create_invitation(s, academy.api.settings, c, g, None))


def _account(academy: Academy):
    return _db(academy, lambda s, c, g: golfer_account(s, g))


def _revoke(academy: Academy) -> None:
    _db(academy, revoke_access)


@FUZZ
@given(
    token=st.one_of(TEXT, st.just(LIVE)),
    email=st.one_of(TEXT, st.just("fuzzed@example.com")),
    password=st.one_of(TEXT, st.just(GOLFER_PASSWORD)),
    confirm=st.one_of(TEXT, st.just(GOLFER_PASSWORD)),
)
def test_accepting_an_invitation(fuzzed, token, email, password, confirm):
    academy, _ = fuzzed
    api = academy.api
    if token == LIVE:
        token = _invitation(academy)
    before = api.rows()
    r = api.client.get("/dashboard/invitation", params={"token": token})
    _check(api, before, r)
    api.client.cookies.clear()
    r = api.client.post(
        "/dashboard/invitation",
        data={"token": token, "email": email, "password": password, "confirm": confirm},
        headers={"Origin": "http://testserver"},
        follow_redirects=False,
    )
    _check(api, before, r)
    made = _account(academy)
    if r.status_code == 303:
        assert r.headers["location"] == "/dashboard/me" and made is not None
        assert made.email == email.strip().lower() and password == confirm
    else:
        assert made is None
    _revoke(academy)  # the next example starts from no account


@FUZZ
@given(golfer_id=st.one_of(IDS, st.just(LIVE)), email=st.one_of(TEXT, st.just("g@example.com")))
def test_inviting_and_revoking(fuzzed, golfer_id, email):
    academy, _ = fuzzed
    api = academy.api
    if golfer_id == LIVE:  # his own golfer's id: the form's fields decide
        golfer_id = str(academy.other["id"])
    for action, data in (("invite", {"email": email}), ("revoke", {})):
        before = api.rows()
        r = academy.as_(
            academy.coach_cookie,
            "POST",
            f"/dashboard/golfers/{quote(golfer_id, safe='')}/{action}",
            data=data,
        )
        _check(api, before, r)
        if r.status_code == 201:
            assert api.rows()["GolferInvitation"] == before["GolferInvitation"] + 1


@FUZZ
@given(
    path=st.sampled_from(
        [
            "/dashboard/me/swings/{}",
            "/dashboard/me/swings/{}/report",
            "/dashboard/me/swings/{}/report.pdf",
            "/dashboard/me/swings/{}/view",
            "/dashboard/me/sessions/{}",
            "/dashboard/me/report?date={}",
        ]
    ),
    value=IDS,
)
@example(path="/dashboard/me/swings/{}", value="..")
@example(path="/dashboard/me/swings/{}/view", value=".")
def test_his_own_pages(fuzzed, path, value):
    academy, cookie = fuzzed
    api = academy.api
    before = api.rows()
    api.client.cookies.clear()
    r = api.client.get(
        path.format(quote(value, safe="")),
        headers={"Cookie": f"{COOKIE}={cookie}"},
        follow_redirects=False,
    )
    _check(api, before, r)
    # The path as sent: the client drops "." and ".." segments, as a browser does, so a value
    # ".." asks for his own page one level up ("/dashboard/me/"), which names no swing.
    sent = r.request.url.path
    if r.status_code < 300 and "/swings/" in path and sent.startswith("/dashboard/me/swings/"):
        # His one swing, and no other, however its id was written ("01", " 1"). A redirect
        # (Starlette's, from "0/" to "0") shows nothing: its target is a value drawn too.
        assert int(value.strip()) == academy.swing["id"], value


def test_an_email_already_taken_makes_no_account(fuzzed):
    academy, _ = fuzzed
    api = academy.api
    link = academy.invite(academy.other["id"])
    before = api.rows()
    r = academy.accept(link, academy.coach_email.upper())
    assert r.status_code == 422 and "email:" in r.text
    assert api.rows() == before and _account(academy) is None
    assert academy.accept(link, unique_email("later")).status_code == 303
    _revoke(academy)


@FUZZ
@given(
    form=st.sampled_from(["email", "password"]),
    value=st.one_of(TEXT, st.just("fuzzed@example.com"), st.just("a fuzzed passphrase")),
    current=st.one_of(TEXT, st.just(GOLFER_PASSWORD)),
    confirm=st.one_of(TEXT, st.just("a fuzzed passphrase")),
)
def test_his_account_forms(fuzzed, form, value, current, confirm):
    """His account page's forms, on the other golfer's account (made for the example and
    revoked after it: a password that changes ends every session, the fixture's golfer's must
    live on).  Refused, nothing is stored and his email and password stay; a 303 changed what
    the form asked, no more."""
    academy, _ = fuzzed
    api = academy.api
    email = unique_email("his-forms")
    accepted = academy.accept(academy.invite(academy.other["id"]), email)
    assert accepted.status_code == 303, accepted.text
    cookie = accepted.cookies[COOKIE]
    data = {"email": value, "current": current}
    if form == "password":
        data = {"current": current, "password": value, "confirm": confirm}
    before = api.rows()
    r = academy.as_(cookie, "POST", f"/dashboard/me/account/{form}", data=data)
    _check(api, before, r)
    account = _account(academy)
    assert account is not None
    if r.status_code == 303:
        assert current == GOLFER_PASSWORD
        if form == "email":
            assert account.email == value.strip().lower()
        else:
            assert value == confirm and academy.sign_in(account.email, value).status_code == 303
    else:
        assert r.status_code == 422, r.text
        assert account.email == email.lower()
        assert academy.sign_in(email, GOLFER_PASSWORD).status_code == 303
    _revoke(academy)
