"""Writers of the results folder of a study."""

from __future__ import annotations

from .folder import PARETO_COLUMNS, write_results
from .formats import csv_text, json_text, toml_text
from .index import index_html

__all__ = ["toml_text", "csv_text", "json_text", "index_html", "PARETO_COLUMNS", "write_results"]
