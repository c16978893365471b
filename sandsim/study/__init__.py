from .collect import *  # noqa: F401,F403
from .collect import __all__  # noqa: F401
