"""Surface remeshing: isotropic and adaptive (Botsch & Kobbelt's split / collapse / flip / relax loop)."""

from .api import RemeshError, RemeshInfo, remesh

__all__ = ["remesh", "RemeshInfo", "RemeshError"]
