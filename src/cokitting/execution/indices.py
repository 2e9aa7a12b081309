"""The indices of section 5.3 by name, and how they are written: a module that imports
nothing, so that a command shows them without importing numpy."""

INDICES = ("productivity", "strain", "cost")
#: Each index's name with its symbol and unit, and its symbol and unit alone (table columns).
INDEX_NAMES = {"productivity": "productivity Λ [obj/s]", "strain": "strain E", "cost": "cost Δ"}
INDEX_SYMBOLS = {"productivity": "Λ [obj/s]", "strain": "E", "cost": "Δ"}
#: Whether a higher value of the index is better.
HIGHER_IS_BETTER = {"productivity": True, "strain": False, "cost": False}
