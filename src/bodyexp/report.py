"""The reproduction report: Fig. 7 and Fig. 8 of both simulations, the paper's claims
checked one by one (4 runs per point as in the paper, and 16 runs with 95% intervals),
as Markdown and as a self-contained HTML page (images and animations embedded)."""

from __future__ import annotations

import base64
import dataclasses
import html
import time
from datetime import datetime
from pathlib import Path

from .claims import Claim, check_claims
from .figures import Point, plot_paper_figures, sweep_points, write_tables
from .store import Store
from .sweep import SweepSpec, config_path, load_spec

SIMS = {
    "sim1": ("Simulation 1", "straightway", "configs/sim1.toml"),
    "sim2": ("Simulation 2", "crossroad", "configs/sim2.toml"),
}
PAPER_FIGURES = {
    7: "Fig. 7 of the paper plots the number of trials to convergence against the road width "
       "x for cases A, B and C (means of 4 runs, a point only where at least 3 of 4 converged). "
       "Its caption: case B did not converge at x = 800, 900 and case C did not converge at "
       "x = 800 (Sim. 1). Sec. 5.2: C converges fastest when the road is wide; B shows large "
       "oscillation; A converges where the others do not.",
    8: "Fig. 8 of the paper plots the number of steps of the converged solution against x. "
       "Sec. 5.2: case A tends to generate better (shorter) solutions than the others.",
}  # fmt: skip


def _spec(store: Store, sim: str) -> SweepSpec:
    stored = store.sweeps()
    for name in (sim, f"{sim}-quick"):
        if name in stored:
            return SweepSpec.from_dict(stored[name])
    return load_spec(config_path(sim))


def _span(store: Store, spec: SweepSpec) -> tuple[float, float]:
    """(wall seconds from the first run's start to the last run's end, CPU seconds)."""
    runs = store.runs({(s.hash, seed) for s, seed in spec.tasks()})
    if not runs:
        return 0.0, 0.0
    t0 = min(datetime.fromisoformat(r["started"]) for r in runs)
    t1 = max(datetime.fromisoformat(r["finished"]) for r in runs)
    return (t1 - t0).total_seconds(), sum(r["seconds"] for r in runs)


def _claims_md(claims: list[Claim]) -> list[str]:
    lines = ["| # | claim (paper, Sec. 5.2) | verdict | numbers |", "|---|---|---|---|"]
    for c in claims:
        ev = c.evidence.replace("|", "/").replace(" // ", "<br>")
        lines.append(f"| {c.number} | {c.text} | **{c.verdict}** | {ev} |")
    return lines


def _animation(store: Store, spec: SweepSpec, points: list[Point], out: Path) -> Path | None:
    """A GIF of case A's converged solution at the narrowest width where A converged."""
    from .animate import animate
    from .replay import replay

    drawn = sorted((p for p in points if p.case == "A" and p.converged), key=lambda p: p.width)
    for p in drawn:
        s = next(s for s in spec.points() if s.case.name == "A" and s.world.width == p.width)
        runs = [r for r in store.runs({(s.hash, spec.seed + k) for k in range(spec.runs)})
                if r["converged"]]  # fmt: skip
        if runs:
            r = runs[0]
            rep = replay(r.settings, r["seed"], r["trials_to_convergence"])
            return animate(rep, out / f"{spec.name}_A_{p.width:g}.gif", fps=12, dpi=70)
    return None


def build_report(db: str | Path, out: str | Path, notes: str | Path | None = None,
                 animations: bool = True) -> list[Path]:  # fmt: skip
    """Write reproduction.md, reproduction.html and their figures into ``out``."""
    t_start = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    store = Store(db, readonly=True)
    sections, claims_in = [], {}
    images: list[tuple[str, Path]] = []
    gifs: list[tuple[str, Path]] = []
    try:
        points_by = {}
        for sim, (label, world, _) in SIMS.items():
            spec = _spec(store, sim)
            p4 = sweep_points(store, dataclasses.replace(spec, runs=min(4, spec.runs)))
            if not any(p.runs for p in p4):
                continue
            points_by[sim] = {"4": p4}
            title = f"{label} ({world}), 4 runs per point"
            files = plot_paper_figures(p4, out / sim, title)
            write_tables(p4, out / sim)
            images += [(f"{title}: Fig. {f.stem[3:]}", f) for f in files if f.suffix == ".png"]
            wall, cpu = _span(store, spec)
            sec = [f"## {label}: {world}", "",
                   f"Sweep `{spec.name}`: widths {spec.axes['world.width'][0]:g}.."
                   f"{spec.axes['world.width'][-1]:g} mm, cases "
                   f"{', '.join(spec.axes['case.name'])}, "
                   f"budget {spec.points()[0].run.trials} trials; {spec.runs} runs per point "
                   f"stored (wall {wall:.0f} s from first start to last end, "
                   f"{cpu:.0f} s of compute).", "",
                   f"![Fig. 7]({sim}/fig7.png)", "", f"*Paper:* {PAPER_FIGURES[7]}", "",
                   f"![Fig. 8]({sim}/fig8.png)", "", f"*Paper:* {PAPER_FIGURES[8]}", "",
                   f"Points (4 runs; values in parentheses are not drawn): see "
                   f"[{sim}/points.md]({sim}/points.md).", ""]  # fmt: skip
            if spec.runs >= 16:
                p16 = sweep_points(store, spec)
                points_by[sim]["16"] = p16
                t16 = f"{label} ({world}), {spec.runs} runs per point"
                files = plot_paper_figures(p16, out / f"{sim}-{spec.runs}", t16)
                write_tables(p16, out / f"{sim}-{spec.runs}")
                images += [(f"{t16}: Fig. {f.stem[3:]}", f) for f in files if f.suffix == ".png"]
                sec += [f"With {spec.runs} runs per point (95% bootstrap intervals shaded, "
                        "convergence rate below):", "",
                        f"![Fig. 7, {spec.runs} runs]({sim}-{spec.runs}/fig7.png)", "",
                        f"![Fig. 8, {spec.runs} runs]({sim}-{spec.runs}/fig8.png)", ""]  # fmt: skip
            if animations:
                gif = _animation(store, spec, p4, out)
                if gif is not None:
                    gifs.append((f"{label}: case A, converged solution", gif))
                    sec += [f"![case A animation]({gif.name})", ""]
            sections.append("\n".join(sec))
        for n in ("4", "16"):
            s1 = points_by.get("sim1", {}).get(n)
            s2 = points_by.get("sim2", {}).get(n)
            if s1 or s2:
                claims_in[n] = check_claims(s1, s2)
    finally:
        store.close()
    md = ["# Reproduction report", "",
          "Generated by `bodyexp report` from the results database "
          f"`{Path(db).name}`; regenerating this page took "
          f"{time.perf_counter() - t_start:.0f} s (the sweeps' own times are given below).", "",
          "Verdicts: **holds** (the claim is seen in at least 75% of the comparisons it "
          "makes), **partly** (40-75%, or in one simulation only), **does not hold**.",
          ""]  # fmt: skip
    if "4" in claims_in:
        md += ["## The paper's claims, 4 runs per point (as in the paper)", "",
               *_claims_md(claims_in["4"]), ""]  # fmt: skip
    if "16" in claims_in:
        md += ["## The same claims, 16 runs per point (95% intervals in the points tables)", "",
               *_claims_md(claims_in["16"]), ""]  # fmt: skip
    md += sections
    if notes:
        md += ["", Path(notes).read_text()]
    md_path = out / "reproduction.md"
    md_path.write_text("\n".join(md) + "\n")
    html_path = out / "reproduction.html"
    html_path.write_text(_html(md, out))
    return [md_path, html_path]


def _embed(path: Path) -> str:
    mime = "image/gif" if path.suffix == ".gif" else "image/png"
    return f"data:{mime};base64,{base64.b64encode(path.read_bytes()).decode()}"


def _inline(text: str) -> str:
    """Escape, then the few inline marks the report uses: **bold**, *em*, `code`."""
    import re

    t = html.escape(text)
    t = re.sub(r"\*\*(.+?)\*\*", r"<b>\1</b>", t)
    t = re.sub(r"\*(.+?)\*", r"<i>\1</i>", t)
    t = re.sub(r"`(.+?)`", r"<code>\1</code>", t)
    t = re.sub(r"\[(.+?)\]\((.+?)\)", r'<a href="\2">\1</a>', t)
    return t.replace("&lt;br&gt;", "<br>")


def _table_html(table: list[list[str]]) -> str:
    head, *rows = table
    th = "".join(f"<th>{_inline(c)}</th>" for c in head)
    trs = "".join("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><tr>{th}</tr>{trs}</table>"


def _html(md_lines: list[str], base: Path) -> str:
    """A self-contained page from the report's own Markdown subset (headings, tables,
    images, paragraphs); images are embedded so the page needs no other file."""
    import re

    body: list[str] = []
    table: list[list[str]] = []
    for line in "\n".join(md_lines).splitlines():
        if line.startswith("|"):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if not all(set(c) <= set("-: ") for c in cells):
                table.append(cells)
            continue
        if table:
            body.append(_table_html(table))
            table = []
        m = re.match(r"!\[(.*?)\]\((.+?)\)", line)
        if m:
            body.append(f'<figure><img alt="{html.escape(m[1])}" src="{_embed(base / m[2])}">'
                        f"<figcaption>{html.escape(m[1])}</figcaption></figure>")  # fmt: skip
        elif line.startswith("#"):
            level = len(line) - len(line.lstrip("#"))
            body.append(f"<h{level}>{_inline(line.lstrip('#').strip())}</h{level}>")
        elif line.strip():
            body.append(f"<p>{_inline(line)}</p>")
    if table:
        body.append(_table_html(table))
    style = ("body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.4}"
             "table{border-collapse:collapse;font-size:90%}td,th{border:1px solid #ccc;"
             "padding:3px 6px;vertical-align:top}img{max-width:100%}")  # fmt: skip
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>bodyexp reproduction report</title><style>{style}</style></head><body>\n"
            + "\n".join(body) + "\n</body></html>\n")  # fmt: skip
