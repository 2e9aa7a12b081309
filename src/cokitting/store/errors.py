"""The run store's one error."""


class StoreError(RuntimeError):
    """The database cannot be opened or used, or a run is not in it."""
