"""Figure functions recreating paper Figs. 2-13, one per figure, each returning a FigureResult.

``FIGURES`` maps the figure number to its function; the report and the CLI use only this.
"""

from ._base import VERDICTS, Claim, FigureResult
from .dynamics import fig06, fig07, fig08, fig09, fig10, fig11, fig12, fig13
from .statics import fig02, fig03, fig04, fig05

FIGURES: dict = {2: fig02, 3: fig03, 4: fig04, 5: fig05, 6: fig06, 7: fig07, 8: fig08,
                 9: fig09, 10: fig10, 11: fig11, 12: fig12, 13: fig13}

__all__ = ["Claim", "FigureResult", "VERDICTS", "FIGURES"]
