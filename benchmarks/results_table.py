"""The benchmarks' results files: a markdown table under a preamble (the machine, the command)."""
from __future__ import annotations

from pathlib import Path


class Table:
    """A markdown table whose rows are printed as they come (a long run shows its progress) and
    written, under its preamble lines and above any closing ones, by `write`."""

    def __init__(self, columns: list[str], preamble: list[str] = ()):
        self.lines = [*preamble, "| " + " | ".join(columns) + " |", "|---" * len(columns) + "|"]

    def add(self, *cells) -> None:
        self.lines.append("| " + " | ".join(str(c) for c in cells) + " |")
        print(self.lines[-1], flush=True)

    def write(self, path, closing: list[str] = ()) -> Path:
        path = Path(path)
        path.write_text("\n".join([*self.lines, *closing]) + "\n")
        return path
