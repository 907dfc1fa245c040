"""Small real meshes and PSLGs shipped inside the package (sources in ``jaxmesh/data/SOURCES.md``)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from .errors import MeshError

__all__ = ["DATASETS", "dataset_path", "load_dataset"]

#: name -> (file, one-line description)
DATASETS = {
    "spot": ("spot.obj", "Spot the cow (Keenan Crane, CC0): closed surface, 2,930 vertices, 5,856 triangles"),
    "blob": ("blob-closed.off", "CGAL blob (CC0): closed surface, 140 vertices, 276 triangles"),
    "joint": ("joint.off", "CGAL joint part (CC0): closed genus-2 surface, 221 vertices, 446 triangles"),
    "dude": ("poly2tri_dude.dat", "poly2tri 'dude' outline with 2 holes (BSD-3-Clause): a PSLG"),
    "water3": ("earcut_water3.json", "earcut water polygon with 5 holes (ISC): a PSLG"),
    "tank": ("poly2tri_tank.dat", "poly2tri 'tank' outline (BSD-3-Clause): a PSLG, 55 vertices, one polygon"),
    "featuretype": ("featuretype.STL", "trimesh's machined CAD part (MIT): pockets, holes, fillets; 2,010 vertices, "
                                       "3,476 triangles, cracked (576 boundary edges)"),
    "fuji": ("fuji.png", "Mt Fuji DEM tile (martini, ISC; Mapbox Terrain-RGB): height field 512x512, 13.7-3751 m"),
    "srtm_boulder": ("srtm_boulder.asc", "NASA SRTM 3'' DEM west of Boulder (landlab, MIT; data public domain): "
                                         "height field of 144 rows x 240 columns, 90 m cells"),
    "hugo_site": ("hugo_site.asc", "landlab's Hugo site watershed (MIT): height field of 55 rows x 76 columns, 10 m cells, NODATA "
                                   "outside the basin"),
    "agisoft_points": ("trimesh_points_agisoft.xyz", "trimesh's Agisoft photogrammetry points (MIT): 100 scan "
                                                     "points, UTM metres"),
}

#: datasets that are height fields (read with read_heightfield) and point clouds (read_points)
HEIGHT_FIELDS = ("fuji", "srtm_boulder", "hugo_site")
POINT_CLOUDS = ("agisoft_points",)


def dataset_path(name: str) -> Path:
    """Filesystem path of a shipped dataset (see :data:`DATASETS`)."""
    if name not in DATASETS:
        raise MeshError(f"unknown dataset {name!r}; available: {', '.join(DATASETS)}")
    path = Path(str(resources.files("jaxmesh") / "data" / DATASETS[name][0]))
    if not path.exists():
        raise MeshError(f"dataset file {path} is missing from the installed package")
    return path


def load_dataset(name: str):
    """Read a shipped dataset: a TriMesh or PSLG (:func:`jaxmesh.read`), a
    :class:`~jaxmesh.io.HeightField` (:data:`HEIGHT_FIELDS`) or an (n, 3) point cloud
    (:data:`POINT_CLOUDS`)."""
    from .io import read, read_heightfield, read_points

    if name in HEIGHT_FIELDS:
        return read_heightfield(dataset_path(name))
    if name in POINT_CLOUDS:
        return read_points(dataset_path(name))
    return read(dataset_path(name))
