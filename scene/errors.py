"""The one error type for bad scene or configuration input."""


class SceneError(ValueError):
    """Bad input: names the field, what is wrong and how to fix it, on one line."""

    def __init__(self, field: str, problem: str, fix: str):
        self.field, self.problem, self.fix = field, problem, fix
        super().__init__(f"{field}: {problem}; {fix}")
