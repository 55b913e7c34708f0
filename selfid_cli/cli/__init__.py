"""The command line: the typer app (main), its commands' output and progress. Parse, call, print."""
