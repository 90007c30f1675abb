"""`python -m fagl_bench` runs the command-line interface."""

from fagl_bench.cli import app

app()
