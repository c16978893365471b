from .paper import *  # noqa: F401,F403
from .paper import __all__  # noqa: F401
