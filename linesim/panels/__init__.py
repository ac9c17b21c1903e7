"""Panels and defects: data model, synthetic generator, GeoJSON / JSON Lines I/O (2.1, 2.4)."""
