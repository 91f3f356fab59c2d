"""Design optimisation: the isolation vs swing trade-off as a Pareto front.

Layer 4 (beside :mod:`hslds.paper` and :mod:`hslds.report`): it searches the designs that
the analyses of layer 3 evaluate.

:func:`optimize_design` searches (NSGA-II, pymoo) a box of design variables for the
Pareto front of competing objectives under constraints, every population evaluated in one
batch (:func:`evaluate_population`: this process, a process pool or Dask), deterministic for
a seed and resumable from a state file. The ready-made objectives and constraints:

==================================  =====================================================
:func:`band_transmissibility`       max or mean T over an operating band (time
                                    integration, worst case over protocols; linear; HB)
:func:`onset_frequency`             where T falls through 0 dB (linear exact, or time)
:func:`swing_deflection`            largest isolator deflection under a rule set's
                                    inclinations (full-model statics)
:func:`isolator_utilisation`        largest utilisation of the isolator limits there
:func:`inclination_margin`          constraint: the rule set's inclination check passes
:func:`stroke`                      static swing offset plus nonlinear peak vibration
:func:`natural_frequencies_outside` constraint: no natural frequency inside a band
:func:`at_most`, :func:`at_least`   any function as a constraint
==================================  =====================================================

The result, :class:`DesignFront`, follows the result contract; ``.to_config(i, path)``
writes a design as a configuration file (:class:`ConfigTemplate`).
"""

from .evaluate import evaluate_design, evaluate_population
from .objectives import (
    DesignFunction,
    at_least,
    at_most,
    band_transmissibility,
    inclination_margin,
    isolator_utilisation,
    natural_frequencies_outside,
    onset_frequency,
    paper_system,
    stroke,
    swing_deflection,
)
from .optimize import PAPER_DESIGNS, optimize_design
from .result import DesignFront, non_dominated
from .template import ConfigTemplate, dumps_toml, paper_template
from .variables import Choice, DesignSpace, Integer, Real, design_space

__all__ = [
    "optimize_design", "DesignFront", "PAPER_DESIGNS", "non_dominated",
    "Real", "Integer", "Choice", "DesignSpace", "design_space",
    "DesignFunction", "band_transmissibility", "onset_frequency", "swing_deflection",
    "isolator_utilisation", "inclination_margin", "stroke", "natural_frequencies_outside",
    "at_most", "at_least", "paper_system",
    "evaluate_population", "evaluate_design",
    "ConfigTemplate", "paper_template", "dumps_toml",
]
