"""The API docs page in headless Chromium: it renders every operation from this server alone,
under the app's Content-Security-Policy, which allows nothing but the page's own origin (and
data: images, which Swagger UI draws its icons with)."""

from __future__ import annotations

import threading
from urllib.parse import urlparse

import pytest
import uvicorn

from app.web_security import CSP
from tests.utils.services import service_env, settings_from
from tests.utils.wait import wait_for


@pytest.fixture(scope="module")
def api_base(tmp_path_factory):
    from app.main import create_app

    app = create_app(settings_from(service_env(tmp_path_factory.mktemp("docs") / "data")))
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=0, log_level="warning"))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    wait_for(lambda: server.started, what="uvicorn to start")
    yield f"http://127.0.0.1:{server.servers[0].sockets[0].getsockname()[1]}"
    server.should_exit = True
    thread.join(timeout=10)


def test_docs_render_every_operation_offline_under_a_strict_csp(page, api_base, artifacts):
    outside: list[str] = []

    def route(r):
        if urlparse(r.request.url).hostname != "127.0.0.1":
            outside.append(r.request.url)  # the machine is offline: nothing may be asked for
            return r.abort()
        return r.continue_()

    page.route("**/*", route)
    page.add_init_script(
        "window.__violations = [];"
        "document.addEventListener('securitypolicyviolation',"
        " e => window.__violations.push(e.violatedDirective + ' ' + e.blockedURI));"
    )
    errors: list[str] = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    assert page.goto(f"{api_base}/api/v1/docs").headers["content-security-policy"] == CSP
    schema = page.request.get(f"{api_base}/api/v1/openapi.json").json()
    ids = {op["operationId"] for path in schema["paths"].values() for op in path.values()}
    wait_for(lambda: page.locator(".opblock").count() == len(ids), what="the operations list")
    shown = page.locator(".opblock-summary-operation-id").all_inner_texts()
    assert set(shown) == ids
    assert page.locator(".info .title").inner_text().startswith("downswing")
    page.screenshot(path=str(artifacts / "api-docs.png"), full_page=False)
    # Opening an operation shows its documented answers, 422 and 401 among them.
    page.locator("#operations-swings-upload_swing .opblock-summary").click()
    wait_for(lambda: page.locator("#operations-swings-upload_swing .responses-table").count())
    codes = page.locator("#operations-swings-upload_swing tr.response").evaluate_all(
        "rows => rows.map(r => r.dataset.code)"
    )
    assert {"201", "401", "404", "413", "415", "422"} <= set(codes)
    assert outside == [] and errors == []
    assert page.evaluate("window.__violations") == []
