"""The API's interactive documentation (Swagger UI), served by the API itself.

The page works offline and needs nothing from another origin: Swagger UI's script and style
come from the ``fastapi-offline`` package (which keeps them up to date), and the page has no
inline script, so a Content-Security-Policy of ``default-src 'self'; img-src 'self' data:``
allows it (Swagger UI draws its icons as ``data:`` SVGs).  The URLs are relative, so the page
works under any root path.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

from fastapi import APIRouter, HTTPException, status
from fastapi.responses import FileResponse, HTMLResponse

_SWAGGER = Path(str(files("fastapi_offline") / "static"))
ASSETS = {
    "swagger-ui-bundle.js": _SWAGGER / "swagger-ui-bundle.js",
    "swagger-ui.css": _SWAGGER / "swagger-ui.css",
    "favicon.png": _SWAGGER / "favicon.png",
    "docs.js": Path(__file__).parent / "static" / "docs.js",
}
PAGE = """<!doctype html>
<html lang="en">
<head>
  <meta charset="utf-8">
  <title>downswing API</title>
  <link rel="icon" type="image/png" href="docs/favicon.png">
  <link rel="stylesheet" href="docs/swagger-ui.css">
</head>
<body>
  <div id="swagger-ui" data-openapi-url="openapi.json"></div>
  <script src="docs/swagger-ui-bundle.js"></script>
  <script src="docs/docs.js"></script>
</body>
</html>
"""

router = APIRouter(include_in_schema=False)


@router.get("/docs", response_class=HTMLResponse)
def docs() -> HTMLResponse:
    return HTMLResponse(PAGE)


@router.get("/docs/{name}")
def asset(name: str) -> FileResponse:
    if name not in ASSETS:
        raise HTTPException(status.HTTP_404_NOT_FOUND, f"no documentation asset {name!r}")
    return FileResponse(ASSETS[name], headers={"Cache-Control": "public, max-age=86400"})
