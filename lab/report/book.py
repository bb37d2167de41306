"""The book report: every worked example's numbers, book vs lab, plus Figs 5.2 and 5.3.

Draws a :class:`~lab.linear.book.BookComparison` (it computes nothing itself). Headless
(matplotlib Agg); every file is written atomically (temporary file + ``os.replace``).
"""
from __future__ import annotations

import io
from pathlib import Path

from ..io import atomic_write_bytes, atomic_write_text, record_outputs

__all__ = ["write_book_report", "book_markdown", "draw_figure"]


def _num(x) -> str:
    if x is None:
        return "—"
    return f"{x:.6g}"


def _cell(text) -> str:
    return str(text).replace("|", "\\|")


def _pct(x) -> str:
    return "—" if x is None else f"{100 * x:.3g} %"


def book_markdown(comparison, figure_files: dict[str, str] | None = None) -> str:
    """The report as Markdown text."""
    s = comparison.summary()
    w = comparison.worst()
    lines = ["# The book's worked examples, reproduced", "",
             "Every number in `lab/data/book/*.toml` (Cook, *Flight Dynamics Principles*) recomputed "
             "from the file's inputs (derivatives or matrices), never from its expected values.", ""]
    lines.append(f"- numbers compared: **{s['rows']}** — " + ", ".join(
        f"{k}: {v}" for k, v in sorted(s["counts"].items())))
    if w is not None:
        lines.append(f"- worst relative difference among matched numbers and corrected errata: "
                     f"**{_pct(w.rel_diff)}** ({w.example}: {w.quantity}; tolerance "
                     f"{_pct(w.tolerance)}, {w.basis})")
    lines.append(f"- every example matched: **{'yes' if s['all_matched'] else 'NO'}**")
    lines += ["", "Status: *match* within tolerance; *erratum* a documented erratum — the lab "
              "matches the corrected value and differs from the printed one by the documented "
              "amount; *discrepancy* the book contradicts itself and the lab agrees with its other "
              "statement (not in the file's errata: listed below); *reference* data reproduced "
              "elsewhere in the lab.", ""]
    for note in comparison.notes:
        lines.append(f"> {note}")
    lines.append("")
    special = [r for r in comparison.rows if r.status in ("erratum", "discrepancy", "MISMATCH")]
    if special:
        lines += ["## Errata and discrepancies", "",
                  "| example | quantity | book (printed) | lab | corrected | status | explanation |",
                  "| --- | --- | --- | --- | --- | --- | --- |"]
        for r in special:
            lines.append(f"| {_cell(r.example)} | {_cell(r.quantity)} | {_num(r.book)} | "
                         f"{_num(r.lab)} | {_num(r.expected)} | {r.status} | {_cell(r.note)} |")
        lines.append("")
    lines += ["## Every number", "",
              "| example | quantity | book | lab | rel. diff | tolerance | status |",
              "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in comparison.rows:
        rd = (f"{r.rel_diff:.2g} (abs)" if r.absolute and r.rel_diff is not None
              else _pct(r.rel_diff))
        if (r.expected is not None and r.book not in (None, 0) and r.lab is not None
                and r.expected != r.book and not r.absolute):
            # an erratum or a discrepancy: the difference is against the corrected (or other printed)
            # value; the printed one's is given too (review: it had read as the difference from the book)
            rd = (f"{_pct(r.rel_diff)} from the corrected {_num(r.expected)}; "
                  f"{_pct(abs(r.lab - r.book) / abs(r.book))} from the printed")
        lines.append(f"| {_cell(r.example)} | {_cell(r.quantity)} | {_num(r.book)} | "
                     f"{_num(r.lab)} | {rd} | "
                     f"{'—' if r.tolerance is None else ('%.2g abs' % r.tolerance if r.absolute else _pct(r.tolerance))} | "
                     f"{r.status} |")
    lines += ["", "Tolerance bases: " + "; ".join(sorted({r.basis for r in comparison.rows
                                                         if r.basis})), ""]
    if figure_files:
        lines += ["## Figures", ""]
        for f in comparison.figures:
            if f.key in figure_files:
                lines += [f"### {f.title}", "", f"![{f.title}]({figure_files[f.key]})", "",
                          f.note, ""]
    return "\n".join(lines) + "\n"


def draw_figure(fig_data):
    """A matplotlib Figure of one :class:`~lab.linear.book.BookFigure`."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.5, 4.0), dpi=110)
    ax = fig.add_subplot(1, 1, 1)
    ax.plot(fig_data.time_s, fig_data.value, lw=1.6)
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(fig_data.ylabel)
    ax.set_title(fig_data.title, fontsize=10)
    ax.grid(True, alpha=0.3)
    if fig_data.note:
        ax.text(0.99, 0.03, fig_data.note, transform=ax.transAxes, ha="right", va="bottom",
                fontsize=8, color="0.3")
    fig.tight_layout()
    return fig


def write_book_report(comparison, out_dir="reports/book") -> dict:
    """Write ``README.md`` and one PNG per figure into ``out_dir``; return the paths written."""
    out = Path(out_dir)
    files = {}
    for f in comparison.figures:
        fig = draw_figure(f)
        buf = io.BytesIO()
        fig.savefig(buf, format="png")
        name = f"{f.key}.png"
        atomic_write_bytes(out / name, buf.getvalue())
        files[f.key] = name
    md = book_markdown(comparison, files)
    atomic_write_text(out / "README.md", md)
    written = {"report": str(out / "README.md"), "figures": [str(out / n) for n in files.values()]}
    record_outputs(out, written, writer="book")
    return written
