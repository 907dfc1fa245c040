"""Genetic retriangulation and Deb's scan-to-mesh pipeline (``jaxmesh.scan_to_mesh``).

Building blocks, for users who want their own objective:

- :mod:`jaxmesh.ga.samples`: :class:`Samples` (the scan points, exact point-in-triangle
  assignment, nearest-point snapping) and :class:`Evaluation` (one candidate's
  triangulation and per-triangle errors);
- :mod:`jaxmesh.ga.fitness`: the batched JAX fitness (:func:`population_measures`,
  :class:`FitnessWeights`, :func:`evaluate_population`) and its NumPy twin;
- :mod:`jaxmesh.ga.population`: the population GA (:func:`run_ga`, :class:`GAOptions`)
  and its operators (:func:`crossover`, :func:`mutate`, :func:`tournament`);
- :mod:`jaxmesh.ga.tin`: :class:`Tin`, the GA's candidate (a triangulation with per-triangle
  sample statistics), whose children are edited from it in O(change);
- :mod:`jaxmesh.ga.methods`: uniform, greedy insertion, Deb's phase 2
  (:func:`error_driven`) and phase 3 (:func:`deb`);
- :mod:`jaxmesh.ga.prepare`: Deb's phase 1 (merge scans, ICP, crop, duplicates, outliers);
- :func:`error_curve`: errors against vertex count for several methods (Deb's figure 4.9),
  drawn by :func:`jaxmesh.viz.plot_error_curve`.
"""

from .fitness import (
    FitnessWeights,
    Measures,
    evaluate_population,
    fitness_numpy,
    population_measures,
    population_measures_vmap,
)
from .methods import deb, error_driven, greedy, uniform
from .population import GAOptions, GAResult, crossover, mutate, run_ga, tournament
from .prepare import crop, merge_scans, remove_duplicates, remove_outliers, transform_points
from .samples import Evaluation, Samples
from .tin import Tin
from .api import error_curve, samples_of

__all__ = [
    "Samples",
    "Evaluation",
    "Tin",
    "FitnessWeights",
    "Measures",
    "population_measures",
    "population_measures_vmap",
    "evaluate_population",
    "fitness_numpy",
    "GAOptions",
    "GAResult",
    "run_ga",
    "crossover",
    "mutate",
    "tournament",
    "uniform",
    "greedy",
    "error_driven",
    "deb",
    "transform_points",
    "merge_scans",
    "crop",
    "remove_duplicates",
    "remove_outliers",
    "error_curve",
    "samples_of",
]
