"""User text on its way into viser: shown as text, never run as markup.

viser renders ``gui.add_markdown`` content with raw HTML enabled and unsanitised (its client
says so: content "must come from a trusted server"), so a golfer named
``<iframe srcdoc="<script>…">`` would run script on the viewer's origin.  Its other strings
(labels, folder and input titles, dropdown options, notifications) are React text, escaped by
the browser; they still get :func:`plain`, so no control character or line break reaches them.

Every string that came from a user (golfer name, swing label and club, error messages quoting
them) goes through :func:`markdown` or :func:`plain` before viser sees it.
"""

from __future__ import annotations

import re
import string

# CommonMark lets any ASCII punctuation be backslash-escaped, and an escaped character is
# always literal text: no HTML tag, entity, link, emphasis, autolink or table cell can start.
_PUNCTUATION = re.compile(f"([{re.escape(string.punctuation)}])")
_CONTROL = re.compile(r"[\x00-\x1f\x7f-\x9f\u2028\u2029]+")


def plain(text: str) -> str:
    """``text`` on one line: control characters and line breaks become single spaces."""
    return _CONTROL.sub(" ", text).strip()


def markdown(text: str) -> str:
    """``text`` as markdown source that renders to exactly that text, on one line."""
    return _PUNCTUATION.sub(r"\\\1", plain(text))
