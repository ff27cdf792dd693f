"""Command-line front end: each command turns options into one library call."""
