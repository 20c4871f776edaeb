"""planhrc: human-robot cooperative manipulation of articulated objects (planHRC and beyond)."""

from planhrc.errors import PlanhrcError

__version__ = "0.1.0"
__all__ = ["PlanhrcError", "__version__"]
