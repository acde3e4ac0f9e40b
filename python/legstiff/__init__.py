"""legstiff: whole-body stiffness control of legged robots that carry an arm."""
from ._core import *  # noqa: F401,F403
from ._core import __version__  # noqa: F401
from . import models  # noqa: F401
from . import scenario, pipeline  # noqa: F401,E402
