"""Reports: Markdown and figures drawn from result objects (nothing here flies or computes models)."""
from lab.report.book import write_book_report

__all__ = ["write_book_report"]
