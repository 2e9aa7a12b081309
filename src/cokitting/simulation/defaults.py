"""Each study's defaults, in a module that imports nothing, so that a command's help can
show them without importing the run store, the solvers and the simulator."""

#: The alpha study: kits of each size, and the sizes (thesis section 5.2).
ALPHA_KITS_PER_SIZE = 100
ALPHA_KIT_SIZES = (3, 6, 9)
#: The experiment: kitting cycles, and the fewest objects of a cycle (section 5.3).
EXPERIMENT_CYCLES = 3
EXPERIMENT_MIN_OBJECTS = 100
#: The worker study: kits per shift, and shifts.
WORKER_KITS = 100
WORKER_SEEDS = 3
#: The layout study: layouts scored, seeds each is run on, layouts per generation.
LAYOUT_EVALUATIONS = 100
LAYOUT_SEEDS = 3
LAYOUT_POPULATION = 8
