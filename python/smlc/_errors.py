"""smlc.ConfigError and smlc.Problem: invalid input, with every problem the CLI would print."""
from typing import List, NamedTuple


class Problem(NamedTuple):
    """One problem of a configuration: the dotted key, its value as text (numbers at full
    precision), the rule it breaks (with its unit), and where it was found."""
    key: str
    value: str
    rule: str
    severity: str = "error"  # "error" or "warning"
    file: str = ""  # the scenario file, "--set", "<dict>", or "" for a block's config
    line: int = 0  # 1-based, 0 = unknown
    column: int = 0
    run: str = ""  # the [[runs]] entry it belongs to ("" = the file itself)
    text: str = ""  # the line as the CLI prints it

    def __str__(self):
        return self.text or f"{self.key} = {self.value}: {self.rule}"


class ConfigError(ValueError):
    """Invalid configuration or scenario (the CLI's exit 2). `problems` holds every error,
    each a Problem(key, value, rule, ...), in the order the CLI prints them."""

    def __init__(self, message: str, problems: List[Problem] = ()):
        super().__init__(message)
        self.problems = list(problems)
