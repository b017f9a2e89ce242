"""Problem files (TOML): the schema, the reader that validates against it, the builder, the dump.

Only the command line, the batch runner and ``railtune/__init__`` import this
layer; everything below it works on built objects.
"""

from railtune.problemfile.builder import build_problem, load_problem
from railtune.problemfile.dump import dump_problem, problem_tables

__all__ = ["build_problem", "dump_problem", "load_problem", "problem_tables"]
