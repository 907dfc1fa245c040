"""Genetic retriangulation and Deb's scan-to-mesh pipeline."""
