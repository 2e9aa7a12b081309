"""Simulation: the executor on a simulated clock with simulated agents, and the studies.

`simulator.drive` is the discrete-event loop around the clock-free `execution.Executor`;
`agents` are the seeded simulated worker and robot; `run` runs a station; `alpha_study`
and `experiment` regenerate the studies of thesis chapter 5 over the machine's cores.
Nothing here prints: the studies report progress through a callback (the CLI draws it).

The package's names are those its stub (``__init__.pyi``) imports, each imported from its
module when first used, so that a command's help can show a study's defaults without
importing the run store and the solvers.
"""

import lazy_loader

__getattr__, __dir__, __all__ = lazy_loader.attach_stub(__name__, __file__)
