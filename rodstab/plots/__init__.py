"""All plotting lives in this package (numerical modules never import matplotlib).

One module per area (`sim`, and the others as they come); `style()` gives the shared look.
"""
from .style import style
from .sim import plot_static, plot_trajectory

__all__ = ["style", "plot_static", "plot_trajectory"]
