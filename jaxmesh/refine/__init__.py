"""Delaunay refinement: quality meshes from PSLGs (Triangle's ``-q``, ``-a``, ``-D``, ``-Y``, ``-r``)."""

from .refine import INSERTION_RULES, RefineInfo, default_max_steiner, refine

__all__ = ["refine", "RefineInfo", "INSERTION_RULES", "default_max_steiner"]
