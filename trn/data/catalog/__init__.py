"""Crater catalogs in one DataFrame schema, whatever the source, and a spatial index over them."""

from trn.data.catalog.index import CraterIndex
from trn.data.catalog.loaders import (
    read_head,
    read_lroc,
    read_lroc_head,
    read_nasa_csv,
    read_robbins,
    write_nasa_csv,
)
from trn.data.catalog.schema import CatalogError, validate

__all__ = [
    "CatalogError",
    "CraterIndex",
    "read_head",
    "read_lroc",
    "read_lroc_head",
    "read_nasa_csv",
    "read_robbins",
    "validate",
    "write_nasa_csv",
]
