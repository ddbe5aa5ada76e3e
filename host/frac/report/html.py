"""The report page: one self-contained HTML file (CSS and images inline, no script from outside, no network).

:func:`page` assembles sections built with :func:`section`, :func:`figure` and :func:`table`. A small
inline script counts images that failed to decode, writes the count into ``<body data-broken-images>``
and logs each one as a console error, so a headless browser can check the page.
"""

from __future__ import annotations

import html
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

CSS = """
body { font: 14px/1.45 system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; margin: 0; color: #1b1f24; }
header { background: #17324d; color: #fff; padding: 18px 28px; }
header h1 { margin: 0 0 4px 0; font-size: 22px; }
header p { margin: 2px 0; opacity: .9; }
nav { padding: 8px 28px; background: #eef2f6; border-bottom: 1px solid #d0d7de; }
nav a { margin-right: 14px; color: #17324d; text-decoration: none; font-weight: 600; }
main { padding: 0 28px 40px 28px; max-width: 1500px; }
section { border-bottom: 1px solid #d0d7de; padding: 10px 0 18px 0; }
h2 { font-size: 19px; margin: 16px 0 6px 0; }
h3 { font-size: 15px; margin: 14px 0 4px 0; }
pre.command { background: #f6f8fa; border: 1px solid #d0d7de; padding: 6px 10px; overflow-x: auto; font-size: 12px; }
pre.command::before { content: "reproduce: "; color: #57606a; }
figure { margin: 12px 0; }
figure img { max-width: 100%; height: auto; border: 1px solid #e1e4e8; }
figcaption { font-size: 12.5px; color: #373e47; max-width: 1200px; }
table { border-collapse: collapse; margin: 8px 0; font-size: 12.5px; }
th, td { border: 1px solid #d0d7de; padding: 3px 7px; text-align: right; vertical-align: top; }
th { background: #f6f8fa; }
td.text, th.text { text-align: left; }
td.quote { text-align: left; font-style: italic; max-width: 380px; }
td.differs { background: #fff4d6; }
.verdict { font-weight: 700; white-space: nowrap; }
.verdict.holds { color: #116329; } .verdict.partly { color: #9a6700; } .verdict.fails { color: #b42318; }
td.holds { background: #e9f7ec; } td.partly { background: #fff8e1; } td.fails { background: #fdecea; }
.note { color: #57606a; font-size: 12.5px; }
.summary span { margin-right: 16px; }
"""

CHECK_SCRIPT = """
window.addEventListener("load", function () {
  var broken = 0;
  document.querySelectorAll("img").forEach(function (img) {
    if (!img.complete || img.naturalWidth === 0) { broken += 1; console.error("broken image: " + img.alt); }
  });
  document.body.setAttribute("data-broken-images", String(broken));
});
"""


def esc(text: object) -> str:
    return html.escape(str(text), quote=True)


@dataclass(frozen=True)
class FigureRef:
    """A figure of the page: anchor, inline PNG, caption (HTML), and the files written beside the page."""

    anchor: str
    data_uri: str
    caption_html: str
    files: tuple[str, ...]
    alt: str


def figure(ref: FigureRef) -> str:
    links = " ".join(f'<a href="{esc(f)}">{esc(f.rsplit(".", 1)[-1].upper())}</a>' for f in ref.files)
    return (
        f'<figure id="{esc(ref.anchor)}"><img src="{ref.data_uri}" alt="{esc(ref.alt)}">'
        f'<figcaption>{ref.caption_html} <span class="note">[{links}]</span></figcaption></figure>'
    )


def table(
    headers: Sequence[str],
    rows: Iterable[Sequence[object]],
    *,
    text_columns: int = 1,
    cls: str = "",
    row_attrs: Sequence[str] | None = None,
) -> str:
    """A table; the first ``text_columns`` are left-aligned text. A cell given as ``("html", s, css)`` is raw."""
    head = "".join(
        f'<th class="text">{esc(h)}</th>' if i < text_columns else f"<th>{esc(h)}</th>" for i, h in enumerate(headers)
    )
    body = []
    for n, row in enumerate(rows):
        cells = []
        for i, c in enumerate(row):
            if isinstance(c, tuple) and len(c) == 3 and c[0] == "html":
                cells.append(f'<td class="{esc(c[2])}">{c[1]}</td>')
            else:
                cells.append(f'<td class="text">{esc(c)}</td>' if i < text_columns else f"<td>{esc(c)}</td>")
        attrs = f" {row_attrs[n]}" if row_attrs else ""
        body.append(f"<tr{attrs}>{''.join(cells)}</tr>")
    return f'<table class="{esc(cls)}"><thead><tr>{head}</tr></thead><tbody>{"".join(body)}</tbody></table>'


def section(anchor: str, number: int, title: str, command: str, body: str) -> str:
    return (
        f'<section id="{esc(anchor)}" class="report-section" data-section="{esc(anchor)}">'
        f'<h2>{number}. {esc(title)}</h2><pre class="command">{esc(command)}</pre>{body}</section>'
    )


def page(title: str, header_html: str, sections: Sequence[tuple[str, str, str]]) -> str:
    """The whole document; ``sections`` are (anchor, navigation label, section HTML)."""
    nav = "".join(f'<a href="#{esc(a)}">{esc(label)}</a>' for a, label, _ in sections)
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f'<meta name="viewport" content="width=device-width"><title>{esc(title)}</title><style>{CSS}</style>'
        f'</head><body data-broken-images="unchecked"><header>{header_html}</header><nav>{nav}</nav><main>'
        + "".join(body for _, _, body in sections)
        + f"</main><script>{CHECK_SCRIPT}</script></body></html>\n"
    )
