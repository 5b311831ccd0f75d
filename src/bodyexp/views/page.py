"""A self-contained HTML page from Markdown that may hold text from others.

The report's Markdown holds text read from databases and files (sweep names, a notes
file); a page made from it must run nothing and load nothing. So the Markdown is parsed
by markdown-it-py with raw HTML off, every link and image is checked on the parsed
tokens, and the rendered HTML goes through the nh3 allow-list sanitizer:

- an image is embedded (as a data URL) only when it is one of the files the caller wrote
  into the page's folder and names; any other image becomes its alt text;
- a link keeps its target only when it is ``http``, ``https`` or ``mailto``, or a
  relative path that stays inside the page's folder;
- the page declares a content security policy that forbids scripts and every load but
  its own embedded images and style.
"""

from __future__ import annotations

import base64
import os
import re
import stat
from pathlib import Path, PurePosixPath
from urllib.parse import unquote, urlsplit

#: The HTML the page may hold.
TAGS = {"h1", "h2", "h3", "h4", "h5", "h6", "p", "ul", "ol", "li", "table", "thead", "tbody",
        "tr", "th", "td", "em", "strong", "code", "pre", "a", "img", "br", "hr", "blockquote",
        "figure", "figcaption"}  # fmt: skip
ATTRIBUTES = {"a": {"href"}, "img": {"src", "alt"}, "th": {"style"}, "td": {"style"}}
LINK_SCHEMES = ("http", "https", "mailto")
IMAGE_TYPES = {".png": "image/png", ".gif": "image/gif"}
#: Every load but the page's own embedded images and style is refused by the browser.
POLICY = ("default-src 'none'; img-src data:; style-src 'unsafe-inline'; base-uri 'none'; "
          "form-action 'none'")  # fmt: skip
STYLE = ("body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.4}"
         "table{border-collapse:collapse;font-size:90%}td,th{border:1px solid #ccc;"
         "padding:3px 6px;vertical-align:top}img{max-width:100%}")  # fmt: skip
_MD_SPECIAL = re.compile(r"([\\`*_{}\[\]()<>#+\-.!|~])")


def md_text(text: object) -> str:
    """``text`` (a name read from a file or a database) as literal Markdown text: its
    Markdown punctuation escaped, line breaks and control characters as spaces."""
    plain = re.sub(r"[\x00-\x1f\x7f]", " ", str(text))
    return _MD_SPECIAL.sub(r"\\\1", plain)


def md_code(text: object) -> str:
    """``text`` (a name read from a file or a database) as a Markdown code span, where
    nothing is interpreted: fenced by more backticks than it holds, control characters
    as spaces."""
    plain = re.sub(r"[\x00-\x1f\x7f]", " ", str(text))
    fence = "`" * (max((len(m) for m in re.findall(r"`+", plain)), default=0) + 1)
    pad = " " if plain.startswith("`") or plain.endswith("`") else ""
    return f"{fence}{pad}{plain}{pad}{fence}"


def safe_link(href: str) -> bool:
    """An ``http``, ``https`` or ``mailto`` URL, or a relative path inside the folder."""
    href = href.strip()
    if not href or any(ord(c) < 32 for c in href) or "\\" in href:
        return False
    parts = urlsplit(href)
    if parts.scheme:
        return parts.scheme.lower() in LINK_SCHEMES and (parts.scheme.lower() == "mailto"
                                                         or bool(parts.netloc))  # fmt: skip
    if parts.netloc or href.startswith("/"):
        return False
    path = _decoded(parts.path)  # "%2e%2e/" is "../" to a browser; "%252e" decodes twice
    if path is None or path.startswith("/") or "\\" in path or any(ord(c) < 32 for c in path):
        return False
    return ".." not in PurePosixPath(path).parts


def _decoded(text: str, rounds: int = 4) -> str | None:
    """``text`` percent-decoded until it no longer changes (None if it still does after
    ``rounds``: a link encoded that often is no link of ours)."""
    for _ in range(rounds):
        plain = unquote(text)
        if plain == text:
            return text
        text = plain
    return None


def _embed(folder: Path, name: str) -> str | None:
    """The data URL of image ``name`` in ``folder``: a regular file, not a link."""
    suffix = PurePosixPath(name).suffix.lower()
    if suffix not in IMAGE_TYPES or not safe_link(name) or urlsplit(name).scheme:
        return None
    path = folder.joinpath(*PurePosixPath(name).parts)
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
    except OSError:
        return None
    with os.fdopen(fd, "rb") as f:
        if not stat.S_ISREG(os.fstat(f.fileno()).st_mode):
            return None
        data = f.read()
    return f"data:{IMAGE_TYPES[suffix]};base64,{base64.b64encode(data).decode()}"


def _attribute(tag: str, attr: str, value: str) -> str | None:
    """nh3's last word on every attribute: only our own embedded images, safe links."""
    if tag == "img" and attr == "src":
        ok = any(value.startswith(f"data:{t};base64,") for t in IMAGE_TYPES.values())
        return value if ok else None
    if tag == "a" and attr == "href":
        return value if safe_link(value) else None
    if attr == "style":
        return value if re.fullmatch(r"text-align:\s*(left|right|center);?", value) else None
    return value


def render(markdown: str, folder: Path, images: set[str], title: str) -> str:
    """The page of ``markdown``; ``images`` are the names (relative to ``folder``) of the
    image files the caller wrote there, the only ones embedded."""
    import nh3
    from markdown_it import MarkdownIt
    from markdown_it.token import Token

    md = MarkdownIt("commonmark", {"html": False}).enable("table")
    tokens = md.parse(markdown)

    def check(tokens: list[Token]) -> None:
        for k, tok in enumerate(tokens):
            if tok.children:
                check(tok.children)
            if tok.type == "image":
                src = str(tok.attrGet("src") or "")
                url = _embed(folder, src) if src in images else None
                if url is None:
                    alt = "".join(c.content for c in tok.children or [])
                    text = Token("text", "", 0)
                    text.content = f"[image not shown: {alt}]"
                    tokens[k] = text
                else:
                    tok.attrSet("src", url)
            elif tok.type == "link_open":
                href = str(tok.attrGet("href") or "")
                if not safe_link(href):
                    tok.attrs.pop("href", None)

    check(tokens)
    body = md.renderer.render(tokens, md.options, {})
    body = nh3.clean(body, tags=TAGS, attributes=ATTRIBUTES, attribute_filter=_attribute,
                     url_schemes={"http", "https", "mailto", "data"},
                     link_rel="noopener noreferrer")  # fmt: skip
    from html import escape

    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<meta http-equiv=\"Content-Security-Policy\" content=\"{POLICY}\">"
            f"<title>{escape(title)}</title><style>{STYLE}</style></head><body>\n"
            f"{body}</body></html>\n")  # fmt: skip
