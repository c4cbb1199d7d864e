"""The error types for bad input: a scene's (SceneError) and a solver setting's (ConfigError), both
InputError, which names the field, what is wrong and how to fix it, on one line."""


class InputError(ValueError):
    """Bad input: names the field, what is wrong and how to fix it, on one line."""

    def __init__(self, field: str, problem: str, fix: str):
        self.field, self.problem, self.fix = field, problem, fix
        super().__init__(f"{field}: {problem}; {fix}")

    def __reduce__(self):
        # rebuilt from its three parts, so that a refusal in a worker process (the bench's scaling
        # children, dask tasks) reaches the parent as itself instead of breaking the pool
        return type(self), (self.field, self.problem, self.fix)


class SceneError(InputError):
    """Bad scene input: geometry, material, edges, loads, receivers, outputs."""


class ConfigError(InputError):
    """A solver setting that is invalid, or that does not apply to the scene (config.*, --options)."""
