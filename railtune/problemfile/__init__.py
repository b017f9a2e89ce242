"""Problem files (TOML): the schema, the reader that validates against it, and the builder.

Only the command line, the batch runner and ``railtune/__init__`` import this
layer; everything below it works on built objects.
"""

from railtune.problemfile.builder import build_problem, load_problem

__all__ = ["build_problem", "load_problem"]
