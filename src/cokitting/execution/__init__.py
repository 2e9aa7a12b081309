"""Executing kits: the clock-free executor shared by the simulator and the live cell.

`Executor` turns timestamped events into commands (`events`), records what it decides
through a `Recorder` (`records`), and `metrics` computes the indices of section 5.3 from
the kits it executed.

The package's names are those its stub (``__init__.pyi``) imports, each imported from its
module when first used, so that a command's options can name `Mode` (`choices`) without
importing numpy, pydantic and the scheduler with the executor.
"""

import lazy_loader

__getattr__, __dir__, __all__ = lazy_loader.attach_stub(__name__, __file__)
