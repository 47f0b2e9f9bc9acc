"""The self-contained ``report.html`` of a sweep (:func:`write_report`) and its figures."""

from .html import write_report

__all__ = ["write_report"]
