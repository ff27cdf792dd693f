"""Tests of fdtool.sim."""
