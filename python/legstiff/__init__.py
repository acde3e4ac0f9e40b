"""legstiff: whole-body stiffness control of legged robots that carry an arm."""
from ._core import *  # noqa: F401,F403
from ._core import __version__  # noqa: F401
from . import models  # noqa: F401
from . import scenario, pipeline  # noqa: F401,E402
# The steps `legstiff run` composes, for any other engine: plan (27), the timed reference, the controller.
from .pipeline import controller, plan, prepare, reference, run  # noqa: F401,E402
