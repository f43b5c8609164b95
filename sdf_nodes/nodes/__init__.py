"""Importing this package declares every node type in sdf_nodes.catalog.CATALOG."""
from . import primitives, booleans, domain, building, heightfield, profiles, fields, meshgrid  # noqa: F401
